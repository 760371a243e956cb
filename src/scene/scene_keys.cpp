#include <fmt/format.h>

#include <algorithm>

#include "key_schema.h"
#include "tof/core/constants.h"
#include "tof/core/error.h"
#include "tof/core/text.h"
#include "tof/scene/scene_keys.h"

namespace tof {
namespace {

// The longest sequence: meta.json lists every frame (about 1 kB each with four phase images).
// Longer recordings are split into scenes with consecutive sequence.start_time_s.
constexpr int kMaxFrames = 100000;
// Light transport: reflections per path, paths per camera sample, bins of the transient.
constexpr int kMaxBounces = 16;
constexpr int kMaxIndirectSamples = 65536;
constexpr int kMaxTransientBins = 65536;

}  // namespace

const std::vector<KeyDecl<SensorDesc>>& sensor_keys() {
  static const std::vector<KeyDecl<SensorDesc>> keys = {
      {.key = "`preset`",
       .unit = "–",
       .default_text = "none",
       .range_text = "a name from `tofsim presets`",
       .meaning = "start from a real camera ([presets.md](presets.md)); every key the scene gives overrides the "
                  "preset's (see below)"},
      {.key = "`resolution`",
       .unit = "px",
       .default_text = "`[176, 144]`",
       .range_text = "each 1..16384",
       .meaning = "width, height"},
      {.key = "`fov_deg`",
       .unit = "degree",
       .default_text = "`60.0`",
       .range_text = "(0, 180)",
       .meaning = "horizontal field of view of the pinhole; fx = fy = W / (2 tan(fov/2))"},
      {.key = "`fx`, `fy`",
       .unit = "px",
       .default_text = "from `fov_deg`",
       .range_text = "> 0",
       .meaning = "focal lengths; both or neither; not with `fov_deg`"},
      {.key = "`cx`, `cy`",
       .unit = "px",
       .default_text = "`(W-1)/2`, `(H-1)/2`",
       .range_text = "any",
       .meaning = "principal point (pixel centres at integer coordinates)"},
      {.key = "`distortion`",
       .unit = "–",
       .default_text = "`[0, 0, 0, 0, 0]`",
       .range_text = "5 or 8 finite numbers (`fisheye`: 4); must not fold over inside the image",
       .meaning = "OpenCV's coefficients in its order: k1, k2, p1, p2, k3 (Brown-Conrady), or k1, k2, p1, p2, k3, k4, "
                  "k5, k6 (the rational model, radial (1 + k1 r^2 + k2 r^4 + k3 r^6) / (1 + k4 r^2 + k5 r^4 + k6 "
                  "r^6)); with `distortion_model = \"fisheye\"` k1, k2, k3, k4 (theta_d = theta (1 + k1 theta^2 + "
                  "... + k4 theta^8)). Inverted exactly per pixel"},
      {.key = "`distortion_model`",
       .unit = "–",
       .default_text = "`\"opencv\"`",
       .range_text = "`opencv`, `fisheye`",
       .meaning = "the lens model `distortion` belongs to: `opencv` (cv::projectPoints: Brown-Conrady or rational by "
                  "the number of coefficients) or `fisheye` (cv::fisheye, Kannala-Brandt; fields of view below 180 "
                  "degrees)",
       .member = enum_member<&SensorDesc::distortion_model>(),
       .meta = KeyMeta::always},
      {.key = "`modulation_frequency_hz`",
       .unit = "Hz",
       .default_text = "`20e6`",
       .range_text = "1e3 to 1e11",
       .meaning = "modulation frequency",
       .member = &SensorDesc::modulation_frequency_hz,
       .range = Range{1e3, 1e11, false, false},
       .meta = KeyMeta::always},
      {.key = "`modulation_frequencies_hz`",
       .unit = "Hz",
       .default_text = "none",
       .range_text = "1 to 16 distinct values > 0",
       .meaning = "several frequencies: `phases` images at each, in the order given, back to back (the same as writing "
                  "the `[[exposure]]` tables); not with `modulation_frequency_hz` or `[[exposure]]`"},
      {.key = "`phases`",
       .unit = "–",
       .default_text = "`4`",
       .range_text = "3..64",
       .meaning = "phase images per frame, offsets 2 pi i / phases",
       .member = &SensorDesc::phases,
       .integer_min = 3,
       .integer_max = 64,
       .meta = KeyMeta::always},
      {.key = "`frame_rate_hz`",
       .unit = "Hz",
       .default_text = "`30.0`",
       .range_text = "> 0, at most 1e9",
       .meaning = "frame k starts at `start_time_s + k / frame_rate_hz`",
       .member = &SensorDesc::frame_rate_hz,
       .range = Range{0.0, 1e9, true, false},
       .meta = KeyMeta::always},
      {.key = "`exposure_time_s`",
       .unit = "s",
       .default_text = "`1e-3`",
       .range_text = "> 0, at most 1000",
       .meaning = "integration time of one phase image",
       .member = &SensorDesc::exposure_time_s,
       .range = Range{0.0, 1e3, true, false},
       .meta = KeyMeta::always},
      {.key = "`readout_time_s`",
       .unit = "s",
       .default_text = "`0.0`",
       .range_text = "0 to 1000",
       .meaning = "dead time after each phase image",
       .member = &SensorDesc::readout_time_s,
       .range = Range{0.0, 1e3, false, false},
       .meta = KeyMeta::always},
      {.key = "`correlation`",
       .unit = "–",
       .default_text = "`\"sinusoidal\"`",
       .range_text = "`sinusoidal`, `square`, `triangle`, `table`, `harmonics`",
       .meaning = "correlation function of the pixel: `sinusoidal` cos; `square` square-wave light and gating, the "
                  "triangle (8/pi^2) sum cos(n x)/n^2 (wiggle +-8.5 cm at 20 MHz); `triangle` triangle-wave light and "
                  "square gating, the parabola (32/pi^3) sum (-1)^((n-1)/2) cos(n x)/n^3 (wiggle +-5.4 cm); `table` a "
                  "measured one, `correlation_table`; `harmonics` its Fourier coefficients, `correlation_harmonics`",
       .member = enum_member<&SensorDesc::correlation>(),
       .meta = KeyMeta::always},
      {.key = "`correlation_table`",
       .unit = "–",
       .default_text = "–",
       .range_text = "3 to 65536 finite numbers, not all equal",
       .meaning = "with `correlation = \"table\"`: the correlation function at n equidistant phases over one period, "
                  "from phase 0; interpolated by its Fourier series (a cosine sampled at 3 or more phases is exactly "
                  "the sinusoidal model), then shifted to zero mean and scaled to peak 1 (`demodulation_contrast` sets "
                  "the depth)"},
      {.key = "`correlation_harmonics`",
       .unit = "–",
       .default_text = "–",
       .range_text = "1 to 1024 finite numbers, not all 0",
       .meaning = "with `correlation = \"harmonics\"`: c(x) = sum_n h_n cos(n x), n = 1, 2, ..., scaled to peak 1"},
      {.key = "`light_duty_cycle`",
       .unit = "–",
       .default_text = "`0.5`",
       .range_text = "(0, 1)",
       .meaning = "with `correlation = \"square\"`: the fraction of the period the light is on (at half amplitude)",
       .member = &SensorDesc::light_duty_cycle,
       .range = Range{0.0, 1.0, true, true},
       .meta = KeyMeta::when_not_default},
      {.key = "`light_rise_time_s`, `light_fall_time_s`",
       .unit = "s",
       .default_text = "`0.0`",
       .range_text = ">= 0; (rise + fall) / 2 <= min(duty, 1 - duty) / f at every frequency",
       .meaning = "with `correlation = \"square\"`: the light's linear edges (the correlation then depends on the "
                  "frequency; docs/physics.md)"},
      {.key = "`demodulation_cutoff_hz`",
       .unit = "Hz",
       .default_text = "`0` (off)",
       .range_text = ">= 0",
       .meaning = "the contrast falls as C_d / sqrt(1 + (f / f_c)^2) at each exposure's frequency; the low pass's "
                  "phase lag arctan(f / f_c) is not simulated: it is the same at every distance, and a calibrated "
                  "camera removes it with its other constant offsets (docs/physics.md)",
       .member = &SensorDesc::demodulation_cutoff_hz,
       .range = Range::non_negative(),
       .meta = KeyMeta::when_not_default},
      {.key = "`noise`",
       .unit = "–",
       .default_text = "`true`",
       .range_text = "bool",
       .meaning = "false: ideal sensor (no noise stage runs, no ADC rounding)",
       .member = &SensorDesc::noise,
       .meta = KeyMeta::always},
      {.key = "`pixel_pitch_um`",
       .unit = "µm",
       .default_text = "`45.0`",
       .range_text = "> 0",
       .meaning = "pixel pitch",
       .member = &SensorDesc::pixel_pitch_um,
       .range = Range::positive(),
       .meta = KeyMeta::always},
      {.key = "`fill_factor`",
       .unit = "–",
       .default_text = "`1.0`",
       .range_text = "(0, 1]",
       .meaning = "light-sensitive fraction of the pixel: spatial samples cover its central sqrt(ff) x sqrt(ff) square",
       .member = &SensorDesc::fill_factor,
       .range = Range{0.0, 1.0, true, false},
       .meta = KeyMeta::always},
      {.key = "`quantum_efficiency`",
       .unit = "–",
       .default_text = "`0.8`",
       .range_text = "(0, 1]",
       .meaning = "electrons per photon",
       .member = &SensorDesc::quantum_efficiency,
       .range = Range{0.0, 1.0, true, false},
       .meta = KeyMeta::always},
      {.key = "`wavelength_nm`",
       .unit = "nm",
       .default_text = "`850.0`",
       .range_text = "100 to 1e5",
       .meaning = "illumination wavelength",
       .member = &SensorDesc::wavelength_nm,
       .range = Range{100.0, 1e5, false, false},
       .meta = KeyMeta::always},
      {.key = "`demodulation_contrast`",
       .unit = "–",
       .default_text = "`2/pi` = 0.6366",
       .range_text = "(0, 1]",
       .meaning = "C_d of the two-tap pixel against sine light: (A - B) / (A + B) of an unshadowed signal at zero "
                  "phase; 2/pi is the most that sine-modulated light gated by a square two-tap pixel reaches (real "
                  "pixels: 0.3 to 0.8). Square light reaches 4 C_d / pi, triangle light 8 C_d / pi^2 (so with "
                  "`correlation = \"square\"` at most 2/pi)",
       .member = &SensorDesc::demodulation_contrast,
       .range = Range{0.0, 1.0, true, false},
       .meta = KeyMeta::always},
      {.key = "`full_well_e`",
       .unit = "e⁻",
       .default_text = "`1e6`",
       .range_text = "> 0, at most 1e12",
       .meaning = "a tap at or above this saturates",
       .member = &SensorDesc::full_well_e,
       .range = Range{0.0, 1e12, true, false},
       .meta = KeyMeta::always},
      {.key = "`read_noise_e`",
       .unit = "e⁻",
       .default_text = "`0.0`",
       .range_text = "0 to 1e9",
       .meaning = "read noise standard deviation per tap",
       .member = &SensorDesc::read_noise_e,
       .range = Range{0.0, 1e9, false, false},
       .meta = KeyMeta::always},
      {.key = "`aperture_mm`",
       .unit = "mm",
       .default_text = "focal_length_mm / 1.4 (4.9 for the defaults)",
       .range_text = "> 0",
       .meaning = "lens aperture diameter (depth of field; the light it collects, (pi/4) D^2 / (fx fy) per pixel at "
                  "the centre)",
       .member = &SensorDesc::aperture_mm,
       .range = Range::positive(),
       .meta = KeyMeta::always},
      {.key = "`focal_length_mm`",
       .unit = "mm",
       .default_text = "fx x pitch (6.86 for the defaults)",
       .range_text = "> 0",
       .meaning = "lens focal length; alone (without `fov_deg`, `fx`, `fy`) it defines fx = fy = focal_length / "
                  "pixel_pitch; with them it must agree within 1%",
       .member = &SensorDesc::focal_length_mm,
       .range = Range::positive(),
       .meta = KeyMeta::always},
      {.key = "`depth_of_field`",
       .unit = "–",
       .default_text = "`false`",
       .range_text = "bool",
       .meaning = "thin-lens rays through the aperture; needs `sampling.spatial` or `sampling.lens` > 1",
       .member = &SensorDesc::depth_of_field,
       .meta = KeyMeta::always},
      {.key = "`focus_distance_m`",
       .unit = "m",
       .default_text = "`2.0`",
       .range_text = "> 0",
       .meaning = "depth (z) of the plane in focus",
       .member = &SensorDesc::focus_distance_m,
       .range = Range::positive(),
       .meta = KeyMeta::always},
      {.key = "`ambient_w_m2`",
       .unit = "W/m²",
       .default_text = "`0.0`",
       .range_text = "0 to 1e9",
       .meaning = "unmodulated irradiance at every surface",
       .member = &SensorDesc::ambient_w_m2,
       .range = Range{0.0, 1e9, false, false},
       .meta = KeyMeta::always},
      {.key = "`bandpass_width_nm`",
       .unit = "nm",
       .default_text = "`0` (no filter)",
       .range_text = "> 0",
       .meaning = "the sensor's optical bandpass (rectangular, full width); it passes `bandpass_transmission` of the "
                  "signal and of the ambient light, and the illumination's wavelength must lie inside it",
       .member = &SensorDesc::bandpass_width_nm,
       .range = Range::positive(),
       .meta = KeyMeta::by_hand},
      {.key = "`bandpass_centre_nm`",
       .unit = "nm",
       .default_text = "`wavelength_nm`",
       .range_text = "> 0",
       .meaning = "its centre",
       .member = &SensorDesc::bandpass_centre_nm,
       .range = Range::positive(),
       .meta = KeyMeta::by_hand},
      {.key = "`bandpass_transmission`",
       .unit = "–",
       .default_text = "`1.0`",
       .range_text = "(0, 1)",
       .meaning = "its peak transmission",
       .member = &SensorDesc::bandpass_transmission,
       .range = Range{0.0, 1.0, false, false},
       .meta = KeyMeta::by_hand},
      {.key = "`ambient_spectrum_nm`, `ambient_spectrum_w_m2_nm`",
       .unit = "nm, W/m²/nm",
       .default_text = "–",
       .range_text = "increasing; >= 0",
       .meaning = "ambient light as a spectral irradiance at the surfaces (piecewise linear, zero outside the table): "
                  "`ambient_w_m2` becomes its integral over the bandpass (e.g. a measured sunlight spectrum such as "
                  "ASTM G173, which has the atmosphere's water band at 940 nm)"},
      {.key = "`ambient_blackbody_k`, `ambient_total_w_m2`",
       .unit = "K, W/m²",
       .default_text = "–",
       .range_text = "> 0, >= 0",
       .meaning = "ambient light as a blackbody of that temperature with that irradiance over all wavelengths (5778 K "
                  "for the sun's shape, without the atmosphere's absorption bands; 2856 K for incandescent light): "
                  "`ambient_w_m2` becomes its share in the bandpass"},
  };
  return keys;
}

const std::vector<KeyDecl<SamplingDesc>>& sampling_keys() {
  static const std::vector<KeyDecl<SamplingDesc>> keys = {
      {.key = "`spatial`",
       .unit = "–",
       .default_text = "`1`",
       .range_text = "1..64",
       .meaning = "spatial x spatial samples per pixel on a stratified grid over the sensitive area; 1 is exactly the "
                  "pixel centre",
       .member = &SamplingDesc::spatial,
       .integer_min = 1,
       .integer_max = 64},
      {.key = "`lens`",
       .unit = "–",
       .default_text = "`1`",
       .range_text = "1..16",
       .meaning = "lens x lens aperture samples per spatial sample (depth of field); spatial² x lens² <= 4096",
       .member = &SamplingDesc::lens,
       .integer_min = 1,
       .integer_max = 16},
      {.key = "`weights`",
       .unit = "–",
       .default_text = "`\"box\"`",
       .range_text = "`box`, `gaussian`, `matrix`",
       .meaning = "weight of each spatial sample in the pixel's sum"},
      {.key = "`gaussian_sigma_px`",
       .unit = "px",
       .default_text = "`0.5`",
       .range_text = "> 0",
       .meaning = "standard deviation of the Gaussian weights around the pixel centre",
       .member = &SamplingDesc::gaussian_sigma_px,
       .range = Range::positive()},
      {.key = "`weight_matrix`",
       .unit = "–",
       .default_text = "–",
       .range_text = "spatial x spatial numbers >= 0, not all 0",
       .meaning = "the weights, row 0 at the top; normalised to sum 1; needs `weights = \"matrix\"`"},
      {.key = "`shadows`",
       .unit = "–",
       .default_text = "`true`",
       .range_text = "bool",
       .meaning = "shadow rays towards illuminators away from the lens (one at the lens never needs them)",
       .member = &SamplingDesc::shadows},
      {.key = "`temporal`",
       .unit = "–",
       .default_text = "`1`",
       .range_text = "1..1024",
       .meaning = "time samples per phase image, at (j + 0.5) / temporal of its exposure",
       .member = &SamplingDesc::temporal,
       .integer_min = 1,
       .integer_max = 1024},
      {.key = "`jitter`",
       .unit = "–",
       .default_text = "`false`",
       .range_text = "bool",
       .meaning = "temporal samples jittered inside their strata, from `--seed`, (seed, frame, exposure, sample)",
       .member = &SamplingDesc::jitter},
      {.key = "`bounces`",
       .unit = "–",
       .default_text = "`0`",
       .range_text = "0..16",
       .meaning = "reflections allowed between the illuminator and the surface a pixel sees (light -> x_k -> ... -> "
                  "x_1 -> x_0 -> pixel); 0: direct light only, the same bytes as a scene without the key",
       .member = &SamplingDesc::bounces,
       .integer_min = 0,
       .integer_max = kMaxBounces,
       .meta = KeyMeta::by_hand},
      {.key = "`indirect_samples`",
       .unit = "–",
       .default_text = "`24` (1 bounce), `48` (2 or more) with `filtered`; `16` with `path_traced`",
       .range_text = "1..65536",
       .meaning = "light paths traced from each camera-ray hit (per spatial x lens x temporal sample); error falls as "
                  "1 / sqrt(paths) or faster (measured in docs/physics.md, \"Light transport\"); the default is what "
                  "the estimator needs for its noise and bias targets on a room (\"Multipath at dataset scale\")",
       .member = &SamplingDesc::indirect_samples,
       .integer_min = 1,
       .integer_max = kMaxIndirectSamples,
       .meta = KeyMeta::by_hand},
      {.key = "`indirect_estimator`",
       .unit = "–",
       .default_text = "`\"filtered\"`",
       .range_text = "`filtered`, `path_traced`",
       .meaning = "how `bounces >= 1` light is estimated: `filtered` adds the `indirect_filter` stage after "
                  "`correlation`, which smooths the light of the sampled paths over each surface (an edge-aware local "
                  "quadratic regression guided by the ground truth; direct light, mirror image sources and glossy "
                  "reflections stay as traced): on a room, 1.3 mm of noise at its default 24 paths (1 bounce) where "
                  "the path tracer with as many paths has 29 mm, tending to `path_traced` as paths grow; "
                  "`path_traced` "
                  "takes the path tracer's estimate as it is (unbiased, the reference) (docs/physics.md, "
                  "\"Multipath at dataset scale\")",
       .member = enum_member<&SamplingDesc::indirect_estimator>(),
       .meta = KeyMeta::by_hand},
      {.key = "`pool_still_paths`",
       .unit = "–",
       .default_text = "`true`",
       .range_text = "bool",
       .meaning = "with `filtered`, in a sequence where nothing moves: every frame takes the same sampled light, the "
                  "mean of the paths of the first min(frames, 1024 / indirect_samples) frames (computed once), so "
                  "frames differ only by sensor noise and more frames give less Monte Carlo error; `false`: each "
                  "frame its own paths",
       .member = &SamplingDesc::pool_still_paths,
       .meta = KeyMeta::by_hand},
      {.key = "`renderer`",
       .unit = "–",
       .default_text = "`\"embree\"`",
       .range_text = "registered renderers",
       .meaning = "the backend that traces the scene"},
  };
  return keys;
}

int indirect_samples_used(const SamplingDesc& s) {
  // The smallest counts measured (bench/multipath_error.py) at which the filtered estimator
  // meets every target on the room; the path tracer's default as it always was.
  constexpr int kFilteredOneBounce = 24, kFilteredMoreBounces = 48, kPathTraced = 16;
  if (s.indirect_samples) return *s.indirect_samples;
  if (s.indirect_estimator == IndirectEstimator::filtered && s.bounces >= 1)
    return s.bounces == 1 ? kFilteredOneBounce : kFilteredMoreBounces;
  return kPathTraced;
}

const std::vector<KeyDecl<SequenceDesc>>& sequence_keys() {
  static const std::vector<KeyDecl<SequenceDesc>> keys = {
      {.key = "`frames`",
       .unit = "–",
       .default_text = "`1`",
       .range_text = "1..100000",
       .meaning = "frames in the sequence",
       .member = &SequenceDesc::frames,
       .integer_min = 1,
       .integer_max = kMaxFrames},
      {.key = "`start_time_s`",
       .unit = "s",
       .default_text = "`0.0`",
       .range_text = "finite",
       .meaning = "the time of frame 0: the start of its acquisition, or its ground truth's time (`time_origin`)",
       .member = &SequenceDesc::start_time_s},
      {.key = "`time_origin`",
       .unit = "–",
       .default_text = "`\"start\"`",
       .range_text = "`start`, `ground_truth`",
       .meaning = "what `start_time_s + k / frame_rate_hz` is for frame k: the start of its first exposure "
                  "(`start`), or its `gt_time_s`, the middle of its acquisition (`ground_truth`: the ground truth "
                  "then shows an animation's frame k exactly, docs/blender.md)",
       .member = enum_member<&SequenceDesc::time_origin>()},
  };
  return keys;
}

const std::vector<KeyDecl<TransientDesc>>& transient_keys() {
  static const std::vector<KeyDecl<TransientDesc>> keys = {
      {.key = "`bins`",
       .unit = "–",
       .default_text = "`512`",
       .range_text = "1..65536",
       .meaning = "histogram bins per pixel",
       .member = &TransientDesc::bins,
       .integer_min = 1,
       .integer_max = kMaxTransientBins},
      {.key = "`bin_m`",
       .unit = "m",
       .default_text = "`0.02`",
       .range_text = "[1e-6, 1e6]",
       .meaning = "bin width in total optical path length (illuminator -> scene -> pixel)",
       .member = &TransientDesc::bin_m,
       .range = Range{1e-6, 1e6, false, false}},
      {.key = "`start_m`",
       .unit = "m",
       .default_text = "`0.0`",
       .range_text = "[0, 1e6]",
       .meaning = "path length at the lower edge of bin 0",
       .member = &TransientDesc::start_m,
       .range = Range{0.0, 1e6, false, false}},
  };
  return keys;
}

namespace {

// The keyframe track's keys, as [camera], [[light]] and [[object]] each have them.
template <auto Member>
KeyDecl<typename MemberOf<decltype(Member)>::Desc> interpolation_key(std::string meaning) {
  return {.key = "`interpolation`",
          .unit = "–",
          .default_text = "`\"linear\"`",
          .range_text = "`linear`, `catmull-rom`",
          .meaning = std::move(meaning),
          .member = enum_member<Member>()};
}
template <auto Member>
KeyDecl<typename MemberOf<decltype(Member)>::Desc> rotation_interpolation_key(std::string meaning) {
  return {.key = "`rotation_interpolation`",
          .unit = "–",
          .default_text = "`\"slerp\"`",
          .range_text = "`slerp`, `squad`",
          .meaning = std::move(meaning),
          .member = enum_member<Member>()};
}
template <auto Member>
KeyDecl<typename MemberOf<decltype(Member)>::Desc> loop_key(std::string meaning) {
  return {.key = "`loop`",
          .unit = "–",
          .default_text = "`false`",
          .range_text = "bool",
          .meaning = std::move(meaning),
          .member = Member};
}

}  // namespace

const std::vector<KeyDecl<CameraDesc>>& camera_keys() {
  static const std::vector<KeyDecl<CameraDesc>> keys = {
      {.key = "`position`",
       .unit = "m",
       .default_text = "`[0, 0, 0]`",
       .range_text = "each within ±1e6",
       .meaning = "optical centre; each within ±1e6 m (also `look_at` and key positions)",
       .member = &CameraDesc::position,
       .range = Range::coordinate()},
      {.key = "`look_at`",
       .unit = "m",
       .default_text = "`[0, 0, -1]`",
       .range_text = "each within ±1e6; not the position",
       .meaning = "a point on the optical axis",
       .member = &CameraDesc::look_at,
       .range = Range::coordinate(),
       .meta = KeyMeta::by_hand},  // not with an orientation
      {.key = "`up`",
       .unit = "–",
       .default_text = "`[0, 1, 0]`",
       .range_text = "not parallel to the view",
       .meaning = "the image's up direction (made orthogonal to the axis)",
       .member = &CameraDesc::up},
      {.key = "`orientation`",
       .unit = "`{ axis, angle_deg }`",
       .default_text = "–",
       .range_text = "axis not zero",
       .meaning = "instead of `look_at`: rotation of the rig frame (x right, y up, looking down -z)"},
      interpolation_key<&CameraDesc::interpolation>("`linear` or `catmull-rom` for key positions"),
      rotation_interpolation_key<&CameraDesc::rotation_interpolation>("`slerp` or `squad` between key orientations"),
      loop_key<&CameraDesc::loop>("repeat the key track (period: first to last key)"),
      {.key = "`keys`",
       .unit = "–",
       .default_text = "`[]`",
       .range_text = "times increasing",
       .meaning = "`{ time_s, position, look_at, up, orientation }`; times increasing. A key without `look_at` or "
                  "`orientation` keeps looking at the static `look_at` point (or keeps the static `orientation`). A "
                  "static `position` (or `look_at`) that every key replaces is an error by `--set` and a note in the "
                  "file, as for objects"},
      {.key = "`from_model`",
       .unit = "`{ object, name }`",
       .default_text = "–",
       .range_text = "an `[[object]]` with a file",
       .meaning =
           "take the camera a model file defines: a glTF camera node (its pose through the node chain of the default "
           "scene; `yfov` over the image's rows, and its `aspectRatio` sets the width when the scene gives no "
           "`sensor.resolution`) or a VRML97 `Viewpoint` (`position`, `orientation` under its transforms; "
           "`fieldOfView`, the "
           "smaller of the two angles); `object` names the `[[object]]` whose file holds it and whose pose (and keys) "
           "carry it, `name` the node's name (glTF) or the Viewpoint's `description` (else its DEF name); without "
           "`name`, the file's first. Not with `position`, `look_at`, `orientation` or `keys`."},
  };
  return keys;
}

const std::vector<KeyDecl<LightDesc>>& light_keys() {
  static const std::vector<KeyDecl<LightDesc>> keys = {
      {.key = "`frame`",
       .unit = "–",
       .default_text = "`\"rig\"`",
       .range_text = "`rig`, `world`",
       .meaning = "`rig`: the light rides on the camera (offset, direction and up in the rig frame); `world`: it stays "
                  "where it is in the scene",
       .member = enum_member<&LightDesc::frame>(),
       .meta = KeyMeta::when_not_default},
      {.key = "`offset`",
       .unit = "m",
       .default_text = "`[0, 0, 0]`",
       .range_text = "each within ±1e6",
       .meaning = "a rig light's position in the camera rig frame (x right, y up, -z forward)"},
      {.key = "`position`",
       .unit = "m",
       .default_text = "– (required)",
       .range_text = "each within ±1e6",
       .meaning = "a world light's position, world coordinates (not with `offset`)"},
      interpolation_key<&LightDesc::interpolation>("as for objects"),
      loop_key<&LightDesc::loop>("as for objects"),
      {.key = "`keys`",
       .unit = "–",
       .default_text = "`[]`",
       .range_text = "as for objects",
       .meaning = "`{ time_s, offset }` (a world light: `{ time_s, position }`): its position over time"},
      {.key = "`power_w`",
       .unit = "W",
       .default_text = "`1.0`",
       .range_text = "0 to 1e9",
       .meaning = "optical power",
       .member = &LightDesc::power_w,
       .range = Range{0.0, 1e9, false, false}},
      {.key = "`cone_deg`",
       .unit = "degree",
       .default_text = "isotropic",
       .range_text = "(0, 360]",
       .meaning = "full angle of a cone about the light's own position and `direction`: it emits P / (2 pi (1 - "
                  "cos(cone / 2))) W/sr inside, nothing outside",
       .member = &LightDesc::cone_deg,
       .range = Range{0.0, 360.0, true, false}},
      {.key = "`direction`",
       .unit = "–",
       .default_text = "`[0, 0, -1]` of the rig (the optical axis)",
       .range_text = "not zero",
       .meaning = "the axis of a cone or profile; a world light with either must give it"},
      {.key = "`profile_theta_deg`",
       .unit = "degree",
       .default_text = "–",
       .range_text = "ascending from 0, at most 180",
       .meaning = "a radiant-intensity profile: the polar angles from the axis at which `profile` is given; beyond the "
                  "last one the light emits nothing"},
      {.key = "`profile_phi_deg`",
       .unit = "degree",
       .default_text = "–",
       .range_text = "ascending in [0, 360)",
       .meaning = "the profile's azimuths, when it varies about the axis (phi = 0 towards direction x up: for a rig "
                  "light along the optical axis, the image's right; 90 towards `up`)"},
      {.key = "`profile`",
       .unit = "–",
       .default_text = "–",
       .range_text = ">= 0, not all 0",
       .meaning = "the relative intensity: one value per polar angle, or one row per polar angle with a value per "
                  "azimuth; bilinear (periodic in phi). The light emits I = P p(theta, phi) / (integral of p over the "
                  "sphere) W/sr, so `power_w` stays its total power"},
      {.key = "`profile_file`",
       .unit = "–",
       .default_text = "–",
       .range_text = "an .npy of shape (polar angles, azimuths)",
       .meaning = "the profile as an image (float32/float64/int32; relative to the scene file), instead of `profile`"},
      {.key = "`up`",
       .unit = "–",
       .default_text = "`[0, 1, 0]` of the light's frame",
       .range_text = "not zero",
       .meaning = "with a profile: where phi = 90 degrees points"},
      {.key = "`emitter_radius_m`",
       .unit = "m",
       .default_text = "`0` (a point)",
       .range_text = "[0, 10)",
       .meaning = "an extended emitter: a disc of this radius across `direction`, centred on the light's position",
       .member = &LightDesc::emitter_radius_m,
       .range = Range{0.0, 10.0, false, false},
       .meta = KeyMeta::when_not_default},  // meta.json: on each of the disc's points
      {.key = "`emitter_points`",
       .unit = "–",
       .default_text = "`8`",
       .range_text = "2..16",
       .meaning =
           "the point lights the disc is read as (each 1/N of the power; they count against the 16 illuminators)"},
      {.key = "`from_model`",
       .unit = "`{ object, name }`",
       .default_text = "–",
       .range_text = "–",
       .meaning = "take lights a model file defines (below); `name` the glTF node's name (else the light's) or the "
                  "VRML97 light's DEF name; without `name`, every light of the file that can be taken"},
      {.key = "`power_w_per_intensity`",
       .unit = "W",
       .default_text = "–",
       .range_text = "0 to 1e9",
       .meaning = "with `from_model`, instead of `power_w`: a point light's power is this times the file's "
                  "intensity (glTF candela, VRML97's 0..1); the intensity is the on-axis radiant intensity, so a "
                  "spot of the same intensity lights its axis equally (its power is the point's times the share of "
                  "the sphere its profile covers) and the file's relative strengths are kept",
       .member = &LightDesc::power_w_per_intensity,
       .range = Range{0.0, 1e9, false, false}},
  };
  return keys;
}

const std::vector<KeyDecl<ObjectDesc>>& object_keys() {
  static const std::vector<KeyDecl<ObjectDesc>> keys = {
      {.key = "`name`",
       .unit = "–",
       .default_text = "`\"object<index>\"`",
       .range_text = "unique",
       .meaning = "unique; used in messages and `--set`"},
      {.key = "`shape`",
       .unit = "–",
       .default_text = "–",
       .range_text = "`plane`, `box`, `sphere`",
       .meaning = "`plane` (faces +z), `box` (centred), `sphere` (centred); or `file`"},
      {.key = "`file`",
       .unit = "–",
       .default_text = "–",
       .range_text = "a model file",
       .meaning = "model file, relative to the scene file"},
      {.key = "`size`",
       .unit = "m",
       .default_text = "plane `[4, 4]`, box `[1, 1, 1]`",
       .range_text = "each in [1e-6, 1e6]",
       .meaning = "plane: width (x), height (y); box: x, y, z; each in [1e-6, 1e6] m"},
      {.key = "`radius`",
       .unit = "m",
       .default_text = "`0.5`",
       .range_text = "[1e-6, 1e6]",
       .meaning = "sphere; in [1e-6, 1e6] m",
       .member = &ObjectDesc::radius,
       .range = Range::extent(),
       .meta = KeyMeta::by_hand},  // a sphere's only
      {.key = "`position`",
       .unit = "m",
       .default_text = "`[0, 0, 0]`",
       .range_text = "each within ±1e6",
       .meaning = "translation; each within ±1e6 m",
       .member = &ObjectDesc::position,
       .range = Range::coordinate()},
      {.key = "`orientation`",
       .unit = "`{ axis = [x, y, z], angle_deg }`",
       .default_text = "no rotation",
       .range_text = "axis not zero",
       .meaning = "rotation (axis normalised; not zero)"},
      {.key = "`scale`",
       .unit = "–",
       .default_text = "`1.0`",
       .range_text = "each in [1e-6, 1e6]",
       .meaning = "number or `[sx, sy, sz]`, each in [1e-6, 1e6]; applied first"},
      {.key = "`nir_reflectivity`",
       .unit = "–",
       .default_text = "from the materials",
       .range_text = "[0, 1]",
       .meaning = "diffuse NIR reflectance 0..1, overrides the model's",
       .member = &ObjectDesc::nir_reflectivity,
       .range = Range::unit()},
      {.key = "`material`",
       .unit = "–",
       .default_text = "`\"diffuse\"`",
       .range_text = "`diffuse`, `glossy`, `mirror`, `model`",
       .meaning = "reflection model: `diffuse` (Lambert), `glossy` (GGX microfacet over a diffuse base), `mirror` "
                  "(perfect specular), or `model` (what the model file's materials say); its own keys (`specular`, "
                  "`roughness`) are in the materials table below"},
      interpolation_key<&ObjectDesc::interpolation>(
          "`linear` or `catmull-rom` (time-parameterised, through every key) for key positions and scales"),
      rotation_interpolation_key<&ObjectDesc::rotation_interpolation>(
          "`slerp` (constant angular speed, shortest path) or `squad` (C1) between key orientations"),
      loop_key<&ObjectDesc::loop>(
          "repeat the key track (period: first to last key); otherwise the pose is held before the first and "
          "after the last key"),
      {.key = "`keys`",
       .unit = "–",
       .default_text = "`[]`",
       .range_text = "times increasing",
       .meaning = "`{ time_s, position, orientation, scale }`; times increasing; what a key omits comes from the "
                  "static value. A static `position`, `orientation` or `scale` that every key sets has no effect: "
                  "given by `--set` (or a viewer edit) it is an error that names the keys to edit "
                  "(`object.N.keys.K.position`); in the file, a note"},
  };
  return keys;
}

const std::vector<KeyDecl<ExposureDesc>>& exposure_keys() {
  static const std::vector<KeyDecl<ExposureDesc>> keys = {
      {.key = "`modulation_frequency_hz`",
       .unit = "Hz",
       .default_text = "`sensor.modulation_frequency_hz`",
       .range_text = "[1e3, 1e11]",
       .meaning = "modulation of this exposure",
       .member = &ExposureDesc::modulation_frequency_hz,
       .range = Range{1e3, 1e11, false, false}},
      {.key = "`phase_offset_deg`",
       .unit = "degree",
       .default_text = "`0.0`",
       .range_text = "finite",
       .meaning = "reference phase offset tau",
       .member = &ExposureDesc::phase_offset_deg},
      {.key = "`start_s`",
       .unit = "s",
       .default_text = "`0.0`",
       .range_text = ">= 0",
       .meaning = "start after the frame's start",
       .member = &ExposureDesc::start_s,
       .range = Range::non_negative()},
      {.key = "`duration_s`",
       .unit = "s",
       .default_text = "`sensor.exposure_time_s`",
       .range_text = "> 0",
       .meaning = "integration time",
       .member = &ExposureDesc::duration_s,
       .range = Range::positive()},
  };
  return keys;
}

std::vector<std::string> object_key_names() {
  std::vector<std::string> names;
  for (const auto& k : object_keys()) names.push_back(k.name());
  return names;
}

const std::vector<std::string>& described_tables() {
  static const std::vector<std::string> tables = {"sensor", "sampling", "sequence",  "camera",
                                                  "light",  "object",   "transient", "exposure"};
  return tables;
}

namespace {

// Markdown's code marks out, for plain text.
std::string without_backticks(const std::string& text) {
  std::string out;
  for (char c : text)
    if (c != '`') out += c;
  return out;
}

template <class Desc>
std::string markdown_of(const std::vector<KeyDecl<Desc>>& keys) {
  std::string out = "| key | unit | default | range | status | meaning |\n|---|---|---|---|---|---|\n";
  for (const KeyDecl<Desc>& k : keys)
    out += fmt::format("| {} | {} | {} | {} | done | {} |\n", k.key, k.unit, k.default_text, k.range_text, k.meaning);
  return out;
}

template <class Desc>
std::string text_of(const std::string& table, const std::vector<KeyDecl<Desc>>& keys) {
  std::string out = fmt::format("[{}] keys (docs/scene-format.md):\n", table);
  for (const KeyDecl<Desc>& k : keys)
    out +=
        fmt::format("  {} [{}] = {}  ({})\n      {}\n", without_backticks(k.key), k.unit,
                    without_backticks(k.default_text), without_backticks(k.range_text), without_backticks(k.meaning));
  return out;
}

template <class Fn>
std::string for_table(const std::string& table, Fn&& fn) {
  if (table == "sensor") return fn(sensor_keys());
  if (table == "sampling") return fn(sampling_keys());
  if (table == "sequence") return fn(sequence_keys());
  if (table == "transient") return fn(transient_keys());
  if (table == "camera") return fn(camera_keys());
  if (table == "light") return fn(light_keys());
  if (table == "object") return fn(object_keys());
  if (table == "exposure") return fn(exposure_keys());
  throw InputError(fmt::format("no key list for [{}]; there are: {}{}", table, fmt::join(described_tables(), ", "),
                               did_you_mean(table, described_tables())));
}

}  // namespace

std::optional<KeyDoc> describe_key(const std::string& table, const std::string& key) {
  if (std::find(described_tables().begin(), described_tables().end(), table) == described_tables().end())
    return std::nullopt;
  std::optional<KeyDoc> found;
  for_table(table, [&](const auto& keys) {
    for (const auto& k : keys)
      if (!found && k.documents(key))
        found = KeyDoc{k.unit, without_backticks(k.default_text), without_backticks(k.range_text),
                       without_backticks(k.meaning)};
    return std::string();
  });
  return found;
}

std::string describe_keys_markdown(const std::string& table) {
  return for_table(table, [](const auto& keys) { return markdown_of(keys); });
}

std::string describe_keys_text(const std::string& table) {
  return for_table(table, [&](const auto& keys) { return text_of(table, keys); });
}

bool is_sensor_key(const std::string& key) {
  const auto& keys = sensor_keys();
  return std::any_of(keys.begin(), keys.end(), [&](const KeyDecl<SensorDesc>& k) { return k.documents(key); });
}

std::optional<double> sensor_number(const SensorDesc& s, const std::string& key) {
  for (const KeyDecl<SensorDesc>& k : sensor_keys()) {
    if (!k.plain() || k.name() != key) continue;
    return std::visit(
        [&](auto member) -> std::optional<double> {
          using Member = decltype(member);
          if constexpr (std::is_same_v<Member, double SensorDesc::*> || std::is_same_v<Member, int SensorDesc::*>)
            return double(s.*member);
          else if constexpr (std::is_same_v<Member, bool SensorDesc::*>)
            return s.*member ? 1.0 : 0.0;
          else
            return std::nullopt;
        },
        k.member);
  }
  return std::nullopt;
}

void write_plain_sensor_keys(const SensorDesc& s, nlohmann::json& out) { write_plain_keys(s, out, sensor_keys()); }
void write_plain_sampling_keys(const SamplingDesc& s, nlohmann::json& out) {
  write_plain_keys(s, out, sampling_keys());
}
void write_plain_sequence_keys(const SequenceDesc& s, nlohmann::json& out) {
  write_plain_keys(s, out, sequence_keys());
}
void write_plain_transient_keys(const TransientDesc& t, nlohmann::json& out) {
  write_plain_keys(t, out, transient_keys());
}
void write_plain_exposure_keys(const ExposureDesc& e, nlohmann::json& out) {
  write_plain_keys(e, out, exposure_keys());
}
void write_plain_camera_keys(const CameraDesc& c, nlohmann::json& out) { write_plain_keys(c, out, camera_keys()); }
void write_plain_light_keys(const LightDesc& l, nlohmann::json& out) { write_plain_keys(l, out, light_keys()); }
void write_plain_object_keys(const ObjectDesc& o, nlohmann::json& out) { write_plain_keys(o, out, object_keys()); }

}  // namespace tof
