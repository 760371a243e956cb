#pragma once
// The Sensor Simulation Unit's building block (Keller et al. 2007, III-D): a named, documented,
// parameterised step. Sample stages see every gathered sample of every exposure (taps are
// summed over samples before any noise); pixel stages see whole frames of channels.
#include <cstdint>
#include <string>
#include <span>
#include <vector>

#include "tof/core/frame.h"
#include "tof/core/function.h"
#include "tof/core/name_map.h"
#include "tof/core/parameter.h"
#include "tof/core/source_loc.h"

namespace tof {

// What a stage is handed by pointer or reference: a plugin includes the headers of what it
// uses (tof/render/lens.h for the lens, tof/render/sample_buffer.h for a sample stage's
// samples, tof/sensor/schedule.h for the exposures, tof/scene/scene_desc.h for a check), so
// that this header, the plugin interface, stays small and does not change with them.
class Lens;
struct SampleBuffer;
struct FrameTiming;
struct SceneDesc;
struct SensorDesc;
struct LightDesc;
struct TransientDesc;

enum class StageKind { sample, pixel };

using StageParameter = NumberParameter;

// What a pixel stage does to the taps' unit and noise, for the stages after it (the
// demodulation's validity rule, meta.json's phase_unit): taps out = gain x taps in + offset,
// rounded to whole output units when `quantised`, and the temporal noise variance the stage
// adds per tap, in electrons: `variance_per_electron` x the tap's electrons + `variance_e2`.
struct TapModel {
  double gain = 1.0, offset = 0.0;
  bool digitises = false;  // the output is in DN
  bool quantised = false;
  double variance_per_electron = 0.0, variance_e2 = 0.0;
};

// The composition of the pipeline's tap models (Pipeline::tap_chain): what a tap value means
// when the pixel stages have run, and its noise, in output units.
struct TapChain {
  double gain = 1.0, offset = 0.0;  // output = gain x electrons + offset
  bool digitised = false;
  double quantisation_variance = 0.0;                     // output units^2 per tap (1/12 when rounded to whole units)
  double variance_per_electron = 0.0, variance_e2 = 0.0;  // added in electrons, before the gain
  // The variance of one tap difference A - B in output units, for a tap sum `tap_sum` (output units).
  double difference_variance(double tap_sum) const {
    const double above_offset = (tap_sum - 2 * offset) / gain;
    const double electrons = above_offset > 0.0 ? above_offset : 0.0;
    return gain * gain * (variance_per_electron * electrons + 2 * variance_e2) + 2 * quantisation_variance;
  }
};

// What a stage declares about itself; `tofsim stages` and docs/stages.md print exactly this.
struct StageInfo {
  std::string name;
  StageKind kind = StageKind::pixel;
  std::string summary;
  std::vector<StageParameter> parameters;
  std::vector<std::string> reads;  // channels (pixel stages) or sample values (sample stages)
  std::vector<std::string> writes;
  // The [sensor] keys the stage uses (numbers and booleans of docs/scene-format.md): the
  // pipeline hands their values to the factory (StageParams::sensor), so that a stage needs
  // nothing else of the scene's description while it runs.
  std::vector<std::string> sensor_keys;
  std::string example;  // a [[pipeline]] table
  // Text parameters (name -> meaning), all required; and whether any other number in the
  // stage's table or in [parameters] is passed on (as the expression stage's constants).
  NameMap<std::string> text_parameters;
  // Text parameters a table may leave out (name -> meaning); absent ones are not in
  // StageParams::texts.
  NameMap<std::string> optional_text_parameters;
  // The text parameters that name files (relative to the scene's folder): the run's identity
  // hashes what they name.
  std::vector<std::string> file_parameters;
  bool takes_any_number = false;
  // Whether the stage may add channels it does not declare (Python stages): later stages'
  // inputs are then checked when they run instead of when the pipeline is built.
  bool adds_undeclared_channels = false;
  // Optional: the channels a configured instance writes, when they depend on its parameters.
  Function<std::vector<std::string>(const class StageParams&)> writes_of;
  // Optional: refuses scenes the stage cannot serve (throws InputError at `where`).
  Function<void(const SceneDesc& scene, const SourceLoc& where)> check;
  // Optional: a stage that must run before this one. A [[pipeline]] table that adds the stage
  // to the default pipeline places it just before that stage; any other order is refused.
  std::string runs_before;
  // Optional, pixel stages that change the taps' unit or add noise to them.
  Function<TapModel(const StageParams&, const SceneDesc&)> tap_model;
};

// A stage's resolved parameters: its own table's values over the scene's [parameters] over
// the declared defaults.
class StageParams {
 public:
  double number(const std::string& name) const;
  const std::string& text(const std::string& name) const;
  bool has_text(const std::string& name) const { return texts.count(name) > 0; }
  NameMap<double> values;
  NameMap<std::string> texts;
  // The declared sensor keys' values: numbers, and booleans as 0 or 1.
  NameMap<double> sensor;
  double sensor_value(const std::string& key) const;
  // The whole [sensor] description, for a stage whose declared keys have structure (the
  // correlation model's tables); valid while the pipeline is built (copy what is kept).
  const SensorDesc* sensor_desc = nullptr;
  SourceLoc loc;  // the [[pipeline]] table, for errors found while running
  // Where and what the stage serves, for stages that read files or check their sizes.
  std::string scene_directory;
  int width = 0, height = 0;
  // The location of one of the table's values (the table itself when it is not given).
  NameMap<SourceLoc> value_locations;
  SourceLoc loc_of(const std::string& name) const {
    auto it = value_locations.find(name);
    return it == value_locations.end() ? loc : it->second;
  }
};

// What a stage may look at while it runs: the frame's schedule, the lens, the seed, the
// illuminators and the transient's bins. (The sensor keys it declared came with its
// parameters.)
struct StageContext {
  const std::vector<LightDesc>* lights = nullptr;
  const TransientDesc* transient = nullptr;  // null without a [transient] table
  const FrameTiming* timing = nullptr;
  const Lens* lens = nullptr;
  uint64_t seed = 0;
  int width = 0, height = 0;
  const TapChain* tap_chain = nullptr;  // the pipeline's pixel stages, composed
  // Light paths per camera sample behind the frame's sampled_tap_* channels (the scene's
  // indirect samples, times the frames a still sequence pools); 0 without them.
  int sampled_paths = 0;
};

// Per-sample values that sample stages hand to each other within one tile.
struct SampleValues {
  std::vector<float> light_signal_e;   // [sample * lights + light]: modulated photo-electrons
  std::vector<float> ambient_e;        // [sample]: unmodulated photo-electrons
  std::vector<float> return_signal_e;  // [return]: modulated photo-electrons of each of the
                                       // samples' returns (SampleBuffer::returns)
  std::vector<float> scratch;          // [sample]: free for a stage's own use within one call
  std::vector<float> path_delay_m;     // [sample]: extra path length the pixel's delay adds to every
                                       // light path (pixel_delay); empty: none
};

// Per-exposure tap sums of the frame, [exposure][pixel].
// The frame's tap channels (tap_a_<i>, tap_b_<i> per exposure) that sample stages add into,
// pixel-indexed.
struct TapSums {
  std::vector<std::span<float>> a, b;
  // [pixel * bins + bin]: the first exposure's signal electrons over path length, when the
  // scene has [transient] (channel `transient`; else empty).
  std::span<float> transient;
  // Where a pixel stage reads the sampled light apart (the indirect filter): the part of the
  // taps and of the transient that Monte Carlo paths carry (PathReturn::smooth_part) goes here
  // instead (sampled_tap_a_<i>, sampled_tap_b_<i>, sampled_transient); empty otherwise, and
  // then every return goes into the taps.
  std::vector<std::span<float>> sampled_a, sampled_b;
  std::span<float> sampled_transient;
};

class SampleStage {
 public:
  virtual ~SampleStage() = default;
  // Called for every tile of every temporal sample of exposure `exposure`; concurrent calls
  // get different tiles. `time_weight` is 1 / temporal samples.
  virtual void run(const StageContext& context, int exposure, const SampleBuffer& samples, SampleValues& values,
                   TapSums& taps, float time_weight) const = 0;
};

// Which channels exist before a stage runs, and with how many components (0: none), as the
// pipeline's wiring knows them when it is built.
using ChannelLookup = Function<int(const std::string& name)>;

class PixelStage {
 public:
  virtual ~PixelStage() = default;
  virtual void run(const StageContext& context, Frame& frame) const = 0;
  // Refuses (InputError) inputs the stage would fail on when it runs, so that `validate` and
  // render find them before any ray. Stages that read what their parameters name override it.
  virtual void check_inputs(const ChannelLookup& channels) const {}
};

// The work of a pointwise stage on rows [row_begin, row_end) of a frame; called on any thread,
// for disjoint rows at once.
using RowWork = Function<void(int row_begin, int row_end)>;

// A pixel stage whose values at a pixel depend on that pixel's values only (per-pixel
// arithmetic, noise keyed by the pixel's index). The simulator runs consecutive pointwise
// stages together, a block of rows at a time through all of them, so that the block's channels
// stay in cache from one stage to the next: the same bytes as running each stage over the
// whole frame in turn, without reading and writing every tap once per stage.
class PointwiseStage : public PixelStage {
 public:
  // Once per frame, before any row is worked on: adds the channels the stage writes (zeroed)
  // and returns its work on rows. It must not read pixel values: an earlier stage of the same
  // block has added its channels but not yet filled them.
  virtual RowWork prepare(const StageContext& context, Frame& frame) const = 0;
  // prepare, then every row, in parallel blocks.
  void run(const StageContext& context, Frame& frame) const final;
};

}  // namespace tof
