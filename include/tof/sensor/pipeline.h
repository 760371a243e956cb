#pragma once
// The Sensor Simulation Unit: the ordered stages of a scene, built and wired before the first
// ray is cast.
//
// The default PMD pipeline is radiometry, correlation (sample stages), then shot_noise,
// read_noise, saturation, demodulation (pixel stages). A [[pipeline]] table naming one of
// those configures it in place; any other table adds its stage after them, in file order.
// `default_pipeline = false` at the top of the scene runs the [[pipeline]] tables alone.
#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include "tof/render/sample_buffer.h"
#include "tof/scene/scene_desc.h"
#include "tof/sensor/registry.h"

namespace tof {

// Runs `stages` over a frame in order, consecutive pointwise stages fused into one pass over
// blocks of rows.
void run_pixel_stages(const std::vector<std::unique_ptr<PixelStage>>& stages, const StageContext& context,
                      Frame& frame);

class Pipeline {
 public:
  // Throws InputError (at the [[pipeline]] table or key) for an unknown stage or parameter, an
  // out-of-range value, or wiring where a stage reads what no earlier stage writes.
  // Loads the plugins the scene names into `registry` first.
  Pipeline(const SceneDesc& scene, StageRegistry& registry);

  const std::vector<std::unique_ptr<SampleStage>>& sample_stages() const { return sample_; }
  const std::vector<std::unique_ptr<PixelStage>>& pixel_stages() const { return pixel_; }
  const std::vector<std::string>& names() const { return names_; }
  bool has(const std::string& stage) const { return std::find(names_.begin(), names_.end(), stage) != names_.end(); }
  bool empty() const { return sample_.empty() && pixel_.empty(); }
  // The channels the stages write, in stage order, per-phase ones as "name_<i>".
  const std::vector<std::string>& written_channels() const { return written_channels_; }
  // The gathered per-sample values the sample stages read: the renderer fills only these.
  SampleFields sample_fields() const { return sample_fields_; }
  // The pixel stages' tap models composed in order: the taps' unit and noise after them.
  const TapChain& tap_chain() const { return tap_chain_; }
  // Whether a pixel stage reads the sampled paths' light apart (sampled_tap_a_<i>, ...: the
  // indirect filter): the gathering then keeps it out of the taps.
  bool keeps_sampled_light_apart() const { return keeps_sampled_light_apart_; }
  // The files the stages read (their file parameters), the plugins' libraries and the Python
  // stages' module files where they lie beside the scene (else the module's name), resolved.
  const std::vector<std::string>& input_files() const { return input_files_; }

 private:
  // Loads the plugins and Python stages the scene names; true when validate left some out.
  bool load_scene_code(const SceneDesc& scene, StageRegistry& registry);
  // Building: each stage's reads are checked against what the stages before it write (Wiring),
  // then it is made and what it writes is added.
  struct Wiring;
  static const StageInfo& registered(const StageRegistry& registry, const std::string& name, const SourceLoc& where);
  void add_sample_stage(const StageInfo& info, const StageParams& params, const StageDesc* desc, Wiring& wiring,
                        const StageRegistry& registry);
  void add_pixel_stage(const StageInfo& info, const StageParams& params, const StageDesc* desc, Wiring& wiring,
                       const StageRegistry& registry);
  void record_written(const std::string& channel);  // once, in the order first written

  std::vector<std::string> input_files_;
  std::vector<std::unique_ptr<SampleStage>> sample_;
  std::vector<std::unique_ptr<PixelStage>> pixel_;
  std::vector<std::string> names_;
  std::vector<std::string> written_channels_;
  SampleFields sample_fields_ = SampleFields::none();
  TapChain tap_chain_;
  bool keeps_sampled_light_apart_ = false;
};

// The default PMD stages, in order.
const std::vector<std::string>& default_stage_names();
// Those of a scene: with the indirect filter after correlation where its multipath estimator
// is the default one (bounces >= 1, indirect_estimator "filtered").
std::vector<std::string> default_stage_names(const SceneDesc& scene);
// The channels of the sampled paths' light kept apart: sampled_tap_a_<i>, sampled_tap_b_<i>,
// and sampled_transient with [transient].
std::vector<std::string> sampled_light_channels(const SceneDesc& scene);

}  // namespace tof
