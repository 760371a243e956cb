#pragma once
// The parsed scene file (docs/scene-format.md) as plain data: no meshes, no Embree, no
// behaviour. Every value's origin is kept in `locations`, keyed by its dotted path
// ("sensor.fov_deg", "object.2.file", "object.2.keys.1.position"), so that later stages of
// loading can report errors at the right FILE:LINE:COL.
#include <array>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "tof/anim/pose.h"  // Interpolation, RotationInterpolation
#include "tof/core/enum_words.h"
#include "tof/core/source_loc.h"

namespace tof {

class LightProfile;

using Vec2d = std::array<double, 2>;
using Vec3d = std::array<double, 3>;

struct AxisAngle {
  Vec3d axis{0.0, 1.0, 0.0};
  double angle_deg = 0.0;
};

// The scene's words that name one of a few choices, as enums: each enum's words, in its
// order, are EnumWords<E>::names (tof/core/enum_words.h: the reader reads them, meta.json
// writes them, `tofsim keys` lists them), so no code compares a key's value as a string.

// The keyframe tracks' interpolation (`interpolation`, `rotation_interpolation`).
template <>
struct EnumWords<Interpolation> {
  static constexpr std::array<const char*, 2> names = {"linear", "catmull-rom"};
};
template <>
struct EnumWords<RotationInterpolation> {
  static constexpr std::array<const char*, 2> names = {"slerp", "squad"};
};

// sensor.distortion_model: OpenCV's lens models.
enum class DistortionModel { opencv, fisheye };
template <>
struct EnumWords<DistortionModel> {
  static constexpr std::array<const char*, 2> names = {"opencv", "fisheye"};
};

// sensor.correlation: the pixel's correlation function (docs/physics.md).
enum class CorrelationFunction { sinusoidal, square, triangle, table, harmonics };
template <>
struct EnumWords<CorrelationFunction> {
  static constexpr std::array<const char*, 5> names = {"sinusoidal", "square", "triangle", "table", "harmonics"};
};

// sampling.indirect_estimator.
enum class IndirectEstimator { path_traced, filtered };
template <>
struct EnumWords<IndirectEstimator> {
  static constexpr std::array<const char*, 2> names = {"path_traced", "filtered"};
};

// sequence.time_origin.
enum class TimeOrigin { start, ground_truth };
template <>
struct EnumWords<TimeOrigin> {
  static constexpr std::array<const char*, 2> names = {"start", "ground_truth"};
};

struct SensorDesc {
  std::string preset;  // `preset = "NAME"` (sensor_presets.h): the values it started from; empty: none
  int width = 176;
  int height = 144;
  double fov_deg = 60.0;  // used when fx/fy are absent
  std::optional<double> fx, fy, cx, cy;
  // OpenCV's lens models (docs/scene-format.md): opencv with 5 coefficients (k1 k2 p1 p2 k3,
  // Brown-Conrady) or 8 (k1 k2 p1 p2 k3 k4 k5 k6, the rational model); fisheye with 4
  // (Kannala-Brandt k1 k2 k3 k4).
  DistortionModel distortion_model = DistortionModel::opencv;
  std::vector<double> distortion{0, 0, 0, 0, 0};
  double modulation_frequency_hz = 20e6;
  // Several frequencies, `phases` images each, back to back (read as [[exposure]] tables, which
  // it fills in); empty: one frequency.
  std::vector<double> modulation_frequencies_hz;
  int phases = 4;
  double frame_rate_hz = 30.0;
  double exposure_time_s = 1e-3;
  double readout_time_s = 0.0;
  CorrelationFunction correlation = CorrelationFunction::sinusoidal;
  // correlation = "table": the correlation function at n equidistant phases over one period,
  // from phase 0 (interpolated periodically; zero mean and peak 1 after normalising).
  std::vector<double> correlation_table;
  // correlation = "harmonics": c(x) = sum_n h_n cos(n x) for n = 1, 2, ... (scaled to peak 1).
  std::vector<double> correlation_harmonics;
  // correlation = "square": the light's waveform against the pixel's square gating. The
  // fraction of the period it is on (at half amplitude) and its linear edges; 0.5 and 0, 0
  // are the ideal square wave (the triangle correlation).
  double light_duty_cycle = 0.5;
  double light_rise_time_s = 0.0;
  double light_fall_time_s = 0.0;
  bool noise = true;
  double pixel_pitch_um = 45.0;
  double fill_factor = 1.0;
  double quantum_efficiency = 0.8;
  double wavelength_nm = 850.0;
  // Sine-modulated light gated by a square two-tap pixel reaches at most 2 / pi (docs/physics.md).
  double demodulation_contrast = 2.0 / 3.14159265358979323846;
  // Above this modulation frequency the contrast rolls off as 1 / sqrt(1 + (f / f_c)^2)
  // (a first-order low pass: the pixel's charge transfer); 0: the same at every frequency.
  double demodulation_cutoff_hz = 0.0;
  double full_well_e = 1e6;
  double read_noise_e = 0.0;
  double aperture_mm = 5.0;  // not given: focal_length_mm / 1.4 (f/1.4)
  // Given without fov_deg / fx / fy it defines fx = fy = focal_length / pixel_pitch
  // (fx_from_focal_length); given with them it must agree within 1%; else it is derived from
  // them (so the default camera is one: fov 60 degrees over 176 px at 45 um is 6.86 mm).
  double focal_length_mm = 8.0;
  bool fx_from_focal_length = false;
  bool depth_of_field = false;
  double focus_distance_m = 2.0;
  double ambient_w_m2 = 0.0;
  // The sensor's optical bandpass filter (rectangular): ambient light from a spectrum is what
  // falls inside it, and it passes `bandpass_transmission` of the ambient and of the signal
  // light. Width 0: no filter is modelled (ambient_w_m2 is the in-band irradiance itself).
  double bandpass_centre_nm = 0.0;  // 0: wavelength_nm
  double bandpass_width_nm = 0.0;
  double bandpass_transmission = 1.0;
  // Ambient light as a spectral irradiance at the surfaces: a table (nm, W/m^2/nm), or a
  // blackbody of a temperature scaled to a total irradiance. ambient_w_m2 is then derived.
  std::vector<double> ambient_spectrum_nm, ambient_spectrum_w_m2_nm;
  double ambient_blackbody_k = 0.0;
  double ambient_total_w_m2 = 0.0;
};

enum class SampleWeights { box, gaussian, matrix };
template <>
struct EnumWords<SampleWeights> {
  static constexpr std::array<const char*, 3> names = {"box", "gaussian", "matrix"};
};

struct SamplingDesc {
  int spatial = 1;
  int temporal = 1;
  int lens = 1;  // lens x lens aperture samples per spatial sample (depth of field)
  SampleWeights weights = SampleWeights::box;
  double gaussian_sigma_px = 0.5;
  std::vector<double> weight_matrix;  // spatial x spatial, row-major from the top-left
  bool shadows = true;                // shadow rays towards illuminators away from the lens
  bool jitter = false;                // temporal samples jittered within their strata (from the seed)
  // Light transport (docs/physics.md): reflections allowed between the illuminator and the
  // surface a pixel sees (0: direct light only), and paths traced from each camera-ray hit.
  int bounces = 0;
  // Paths per camera-ray hit as the scene gives them; absent: indirect_samples_used()'s default.
  std::optional<int> indirect_samples;
  // How the indirect light is estimated (docs/physics.md): filtered, the path tracer's sampled
  // part smoothed over each surface; path_traced, the path tracer's estimate as it is.
  IndirectEstimator indirect_estimator = IndirectEstimator::filtered;
  // A still sequence's frames share the sampled light of all their paths (Simulator::pooled_frames).
  bool pool_still_paths = true;
  std::string renderer = "embree";  // a name in the renderer registry
};

// `[transient]`: the pixel's response over optical path length, as channel `transient`.
struct TransientDesc {
  int bins = 512;
  double bin_m = 0.02;   // bin width in total path length (illuminator -> scene -> pixel)
  double start_m = 0.0;  // path length at the lower edge of bin 0
};

// One exposure (phase image) of the frame's schedule, relative to the frame start: an
// `[[exposure]]` table, or one the reader made from [sensor] (ScheduleSource).
struct ExposureDesc {
  double modulation_frequency_hz = 0;
  double phase_offset_deg = 0;
  double phase_offset_rad = 0;  // as the timer unit uses it: 2 pi i / phases exactly for the sensor's own
  double start_s = 0;
  double duration_s = 0;
};

// Where the schedule came from: the sensor's `phases` equally spaced images of one frequency,
// its modulation_frequencies_hz list, or [[exposure]] tables.
enum class ScheduleSource { phases, frequency_list, exposure_tables };

struct SequenceDesc {
  int frames = 1;
  double start_time_s = 0.0;
  // What start_time_s is: start, the start of frame 0's acquisition; ground_truth, frame 0's
  // gt_time_s (the middle of its acquisition), so that frame k's ground truth is at
  // start_time_s + k / frame_rate_hz, as an animation's frame k is.
  TimeOrigin time_origin = TimeOrigin::start;
};

// One keyframe; what it leaves out comes from the owner's static value.
struct PoseKey {
  double time_s = 0.0;
  std::optional<Vec3d> position;
  std::optional<AxisAngle> orientation;
  std::optional<Vec3d> scale;
  std::optional<Vec3d> look_at;  // camera only
  std::optional<Vec3d> up;       // camera only
};

// `from_model = { object, name }`: a camera ([camera]) or lights ([[light]]) a model file
// defines, placed by its object's pose; `name` empty: the file's first camera, or all its lights.
struct FromModel {
  std::string object;
  std::string name;
};

struct CameraDesc {
  std::optional<FromModel> from_model;  // resolved into position / orientation when the models load
  Vec3d position{0, 0, 0};
  Vec3d look_at{0, 0, -1};
  Vec3d up{0, 1, 0};
  std::optional<AxisAngle> orientation;  // instead of look_at: rotation of the rig frame
  Interpolation interpolation = Interpolation::linear;
  RotationInterpolation rotation_interpolation = RotationInterpolation::slerp;
  bool loop = false;
  std::vector<PoseKey> keys;
};

// Illuminators per scene: the renderer's per-sample light arrays are that wide.
constexpr size_t kMaxLights = 16;

// light.frame: what a light's position and direction are given in.
enum class LightFrame { rig, world };
template <>
struct EnumWords<LightFrame> {
  static constexpr std::array<const char*, 2> names = {"rig", "world"};
};

struct LightDesc {
  // The file's light(s) this [[light]] takes (resolved into world lights, one per light of the
  // file, when the models load: see model_light); `from_model_light` then names each one.
  std::optional<FromModel> from_model;
  std::string from_model_light;
  int table_index = -1;  // the [[light]] table it comes from (-1: the default light)
  // With from_model: each light's power is this times the file's intensity (glTF candela,
  // VRML97's 0..1) instead of power_w.
  std::optional<double> power_w_per_intensity;
  // frame = "world": fixed in the scene (position, direction and keys in world coordinates)
  // instead of riding on the camera rig.
  LightFrame frame = LightFrame::rig;
  bool world() const { return frame == LightFrame::world; }
  Vec3d offset{0, 0, 0};  // metres, camera rig frame (a world light: its world position)
  double power_w = 1.0;
  std::optional<double> cone_deg;  // full angle; absent: isotropic
  // The emission axis (a cone's or a profile's), in the light's frame of reference; absent: the
  // rig's -z, the optical axis (a world light with a cone or profile must give it).
  std::optional<Vec3d> direction;
  std::optional<Vec3d> up;  // a profile's phi = 90 degrees leans this way; absent: the frame's +y
  // A radiant-intensity profile I(theta, phi) (light_profile.h), as written (for meta.json) and
  // built; null: none.
  std::vector<double> profile_theta_deg, profile_phi_deg, profile_values;
  std::string profile_file;
  std::shared_ptr<const LightProfile> profile;
  // An extended emitter: a disc of this radius across `direction`, read as `emitter_points`
  // point lights sharing the power (scene.lights holds them; `emitter_of` says whose). 0: a point.
  double emitter_radius_m = 0.0;
  int emitter_points = 0;
  int emitter_of = -1;  // the [[light]] table a disc's point came from; -1: a point light of its own
  Interpolation interpolation = Interpolation::linear;
  bool loop = false;
  std::vector<PoseKey> keys;  // `offset` keys, kept in PoseKey::position
};

enum class BuiltinShape { none, plane, box, sphere };
// `shape`'s words; `none` is no word of a scene's: an object without `shape` is a model file.
template <>
struct EnumWords<BuiltinShape> {
  static constexpr std::array<const char*, 4> names = {"none", "plane", "box", "sphere"};
};

struct ObjectDesc {
  std::string name;
  BuiltinShape shape = BuiltinShape::none;
  std::string file;           // as written in the scene
  std::string resolved_file;  // relative to the scene file's folder
  Vec3d size{1, 1, 1};        // plane uses [0], [1]
  double radius = 0.5;
  Vec3d position{0, 0, 0};
  AxisAngle orientation{};
  Vec3d scale{1, 1, 1};
  std::optional<double> nir_reflectivity;
  // The surface's reflection model, a name in the material registry (render/material.h), and
  // its keys; absent keys take the material's defaults.
  std::string material = "diffuse";
  // The material's own keys as given (specular, roughness, ...: its MaterialInfo declares
  // them): the object's numeric keys of no other meaning, checked when the scene is built.
  std::map<std::string, double> material_parameters;
  Interpolation interpolation = Interpolation::linear;
  RotationInterpolation rotation_interpolation = RotationInterpolation::slerp;
  bool loop = false;
  std::vector<PoseKey> keys;
};

using ParameterValue = std::variant<double, bool, std::string>;

// A [[pipeline]] entry. Its stage-specific keys are checked against the stage's own
// declaration when the pipeline is built, so they are kept here as they were written.
struct StageDesc {
  std::string stage;
  std::string name;  // optional, for --set pipeline.NAME.KEY (else the stage's name, if it appears once)
  std::map<std::string, ParameterValue> values;
  std::map<std::string, SourceLoc> value_locations;
  SourceLoc loc;
};

// The object material that takes each of a model file's materials as the file says:
// glossy where it gives a specular part, diffuse elsewhere (docs/scene-format.md).
inline constexpr const char* kMaterialFromModel = "model";

// "python:" + spec: the stage name of a [[pipeline]] table's python = "module:function".
inline std::string python_stage_name(const std::string& spec) { return "python:" + spec; }

// One `--set KEY=VALUE` override. VALUE is TOML (30e6, true, [1, 2], "text"); a bare word
// that is not TOML is taken as a string.
// One --set KEY=VALUE (VALUE as TOML text), or one --unset KEY (`remove`: the key is taken out
// of the scene, e.g. fov_deg to give fx / fy instead).
struct Override {
  std::string key;
  std::string value;
  bool remove = false;
  bool from_python = false;  // an entry of the Python module's `overrides` dict
  // As the user wrote it: "--set KEY=VALUE" or "--unset KEY" on the command line,
  // "overrides['KEY']=VALUE" or "overrides['KEY']=None" in Python. Messages start with it.
  std::string origin() const {
    if (from_python) return "overrides['" + key + "']=" + (remove ? "None" : value);
    return remove ? "--unset " + key : "--set " + key + "=" + value;
  }
};

struct SceneDesc {
  std::string path;       // the scene file as given
  std::string directory;  // folder that relative paths are resolved against
  int format = 1;
  SensorDesc sensor;
  SamplingDesc sampling;
  SequenceDesc sequence;
  CameraDesc camera;
  std::vector<LightDesc> lights;  // never empty after parsing: defaults to one at the camera
  std::vector<ObjectDesc> objects;
  // The frame's schedule, always explicit after reading: every phase image with its frequency,
  // offset, start and duration, whatever the scene wrote it as (schedule_source).
  std::vector<ExposureDesc> exposures;
  ScheduleSource schedule_source = ScheduleSource::phases;
  // With a schedule of its own (not ScheduleSource::phases): the [sensor] keys it makes moot,
  // e.g. "sensor.phases" under [[exposure]] tables.
  std::vector<std::string> unused_by_schedule;
  std::optional<TransientDesc> transient;  // absent: no transient channel
  std::vector<StageDesc> pipeline;
  bool default_pipeline = true;  // false: only the [[pipeline]] tables run
  std::map<std::string, ParameterValue> parameters;
  std::map<std::string, SourceLoc> locations;
  std::vector<Override> overrides;  // the --set overrides applied, in order (recorded in meta.json)

  // Location of a dotted key, or the scene file itself when the key was defaulted.
  SourceLoc loc(const std::string& dotted_key) const;
  // Phase images per frame: the schedule's.
  int phase_images() const { return int(exposures.size()); }
  // The distinct modulation frequencies of the schedule in the order they are first used.
  std::vector<double> modulation_frequencies_hz() const;
};

Override parse_override(const std::string& key_equals_value);
// --unset KEY.
Override removal_of(const std::string& key);

// The scene file with `overrides` applied, as TOML text that parse_scene_file reads back to
// the same scene (comments and layout are not kept). Relative model (`file`) and `plugin`
// paths are rewritten to stay right from `target_directory`. Throws InputError as
// parse_scene_file does, so only a valid scene is ever written out.
std::string edited_scene_text(const std::string& path, const std::vector<Override>& overrides,
                              const std::string& target_directory);

// A scene file's text, read through the bounded regular-file reader (at most 64 MiB); InputError
// for a missing or unreadable path, a directory, a FIFO or a device.
std::string read_scene_text(const std::string& path);
// Parses and checks a scene file; throws InputError with FILE:LINE:COL on any problem.
SceneDesc parse_scene_file(const std::string& path, const std::vector<Override>& overrides = {});
// Same, from text (tests, the Python module); `path` names it in messages and anchors
// relative file paths.
SceneDesc parse_scene_text(const std::string& text, const std::string& path,
                           const std::vector<Override>& overrides = {});

}  // namespace tof
