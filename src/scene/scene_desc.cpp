#include "tof/scene/scene_desc.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>

#include <Eigen/Geometry>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <spdlog/spdlog.h>
#include <toml++/toml.h>

#include "tof/core/constants.h"
#include "tof/core/error.h"
#include "tof/core/text.h"
#include "tof/core/file_bytes.h"
#include "tof/scene/light_profile.h"
#include "tof/scene/ambient_light.h"
#include "tof/scene/sensor_presets.h"
#include "tof/core/npy.h"
#include "scene_text.h"
#include "key_schema.h"
#include "toml_reader.h"

namespace tof {
namespace fs = std::filesystem;

SourceLoc SceneDesc::loc(const std::string& dotted_key) const {
  auto it = locations.find(dotted_key);
  if (it != locations.end()) return it->second;
  return SourceLoc{path, 0, 0};
}

namespace {

// The default lens speed: the aperture's diameter is the focal length / 1.4 (ToF camera
// lenses are fast, f/1.0 to f/1.6).
constexpr double kDefaultFNumber = 1.4;

AxisAngle read_axis_angle(const toml::node& n, const std::string& path, std::map<std::string, SourceLoc>& locs) {
  auto t = n.as_table();
  if (!t) throw InputError(loc_of(n), fmt::format("{} must be a table {{ axis = [x, y, z], angle_deg = a }}", path));
  TableReader r(*t, path, loc_of(n), locs);
  AxisAngle aa;
  auto axis = r.numbers("axis", 3);
  double norm = std::sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
  if (norm < 1e-12) throw InputError(r.loc("axis"), fmt::format("{}.axis must not be zero", path));
  aa.axis = {axis[0] / norm, axis[1] / norm, axis[2] / norm};
  aa.angle_deg = r.number("angle_deg", 0.0);
  r.finish();
  return aa;
}

Vec3d to_vec3(const std::vector<double>& v) { return {v[0], v[1], v[2]}; }

// scale = 2.0 or scale = [sx, sy, sz]
std::optional<Vec3d> read_scale(TableReader& r) {
  const toml::node* n = r.node("scale");
  if (!n) return std::nullopt;
  if (auto s = number_of(*n)) {
    require_finite(*s, loc_of(*n), r.path("scale"));
    if (!Range::extent().contains(*s))
      throw InputError(loc_of(*n),
                       fmt::format("{} must be {}, got {:g}", r.path("scale"), Range::extent().describe(), *s));
    return Vec3d{*s, *s, *s};
  }
  return to_vec3(r.numbers("scale", 3, Range::extent()));
}

Interpolation read_interpolation(TableReader& r) {
  std::string s = r.string("interpolation", "linear", {"linear", "catmull-rom"});
  return s == "linear" ? Interpolation::linear : Interpolation::catmull_rom;
}

RotationInterpolation read_rotation_interpolation(TableReader& r) {
  return r.string("rotation_interpolation", "slerp", {"slerp", "squad"}) == "slerp" ? RotationInterpolation::slerp
                                                                                    : RotationInterpolation::squad;
}

enum class KeyOwner { object, camera, light, world_light };

std::vector<PoseKey> read_keys(TableReader& owner, KeyOwner who, std::map<std::string, SourceLoc>& locs) {
  std::vector<PoseKey> keys;
  const toml::array* arr = owner.optional_array("keys");
  if (!arr) return keys;
  for (size_t i = 0; i < arr->size(); ++i) {
    const toml::node& n = *arr->get(i);
    std::string path = owner.path(fmt::format("keys.{}", i));
    auto t = n.as_table();
    if (!t) throw InputError(loc_of(n), fmt::format("{} must be a table {{ time_s = ..., position = ... }}", path));
    TableReader r(*t, path, loc_of(n), locs);
    PoseKey key;
    if (!r.has("time_s")) throw InputError(loc_of(n), fmt::format("{} needs time_s", path));
    key.time_s = r.number("time_s", 0.0);
    if (who == KeyOwner::light || who == KeyOwner::world_light) {
      const char* position_key = who == KeyOwner::light ? "offset" : "position";
      if (auto p = r.optional_numbers(position_key, 3, Range::coordinate())) key.position = to_vec3(*p);
      r.finish();
      if (!keys.empty() && !(key.time_s > keys.back().time_s))
        throw InputError(r.loc("time_s"), fmt::format("{}.time_s must be greater than the previous key's ({:g})", path,
                                                      keys.back().time_s));
      keys.push_back(key);
      continue;
    }
    if (auto p = r.optional_numbers("position", 3, Range::coordinate())) key.position = to_vec3(*p);
    if (auto o = r.node("orientation")) key.orientation = read_axis_angle(*o, r.path("orientation"), locs);
    if (who == KeyOwner::camera) {
      if (auto p = r.optional_numbers("look_at", 3, Range::coordinate())) key.look_at = to_vec3(*p);
      if (auto p = r.optional_numbers("up", 3)) key.up = to_vec3(*p);
      if (key.look_at && key.orientation)
        throw InputError(r.loc("orientation"), fmt::format("{}: give look_at or orientation, not both", path));
    } else {
      key.scale = read_scale(r);
    }
    r.finish();
    if (!keys.empty() && !(key.time_s > keys.back().time_s))
      throw InputError(r.loc("time_s"), fmt::format("{}.time_s must be greater than the previous key's ({:g})", path,
                                                    keys.back().time_s));
    keys.push_back(key);
  }
  return keys;
}

// A static pose value that every key replaces has no effect. From --set that edit would be
// accepted and change nothing, so it is an error that says what to edit instead; in the file
// it is a note.
template <class SetsIt>
void check_not_replaced_by_keys(TableReader& r, const char* key, const std::vector<PoseKey>& keys, SetsIt sets_it) {
  if (keys.empty() || !r.has(key) || !std::all_of(keys.begin(), keys.end(), sets_it)) return;
  const SourceLoc where = r.loc(key);
  const std::string message = fmt::format(
      "{} has no effect: each of the {} key{} in {} sets its own {}; edit a key's ({}.K.{}, K from 0), or "
      "remove the keys",
      r.path(key), keys.size(), keys.size() == 1 ? "" : "s", r.path("keys"), key, r.path("keys"), key);
  if (where.is_override()) throw InputError(where, message);
  spdlog::warn("{}: {}", where.str(), message);
}

// The [sensor] keys that describe the optics: a scene that gives any of them replaces all of
// a preset's (a preset's field of view and a scene's focal length would otherwise contradict).
const std::vector<std::string> kOpticsKeys = {"fov_deg", "fx", "fy", "focal_length_mm"};

std::vector<double> read_finite_list(TableReader& r, const std::string& key) {
  std::vector<double> out;
  const toml::array* list = r.optional_array(key);
  if (!list) return out;
  for (size_t i = 0; i < list->size(); ++i) {
    auto v = number_of(*list->get(i));
    if (!v || !std::isfinite(*v))
      throw InputError(loc_of(*list->get(i)), fmt::format("{}[{}] must be a finite number", r.path(key), i));
    out.push_back(*v);
  }
  return out;
}

// `distortion` in the count its model takes (`distortion_model` is read with the plain keys):
// OpenCV's 5 (Brown-Conrady) or 8 (rational), or the fisheye's 4. An ungiven, all-zero list
// takes the model's own count, so `distortion_model = "fisheye"` alone is an ideal fisheye.
void read_distortion(TableReader& r, SensorDesc& s) {
  const bool fisheye = s.distortion_model == "fisheye";
  if (r.has("distortion")) {
    s.distortion = read_finite_list(r, "distortion");
  } else if (std::all_of(s.distortion.begin(), s.distortion.end(), [](double k) { return k == 0; })) {
    s.distortion.assign(fisheye ? 4 : 5, 0.0);
  }
  const size_t n = s.distortion.size();
  const SourceLoc where = r.loc(r.has("distortion") ? "distortion" : "distortion_model");
  if (fisheye && n != 4)
    throw InputError(where, fmt::format("sensor.distortion with distortion_model = \"fisheye\" takes 4 numbers "
                                        "(Kannala-Brandt k1, k2, k3, k4), got {}",
                                        n));
  if (!fisheye && n != 5 && n != 8)
    throw InputError(where, fmt::format("sensor.distortion takes 5 numbers (OpenCV's k1, k2, p1, p2, k3) or 8 (its "
                                        "rational model: k1, k2, p1, p2, k3, k4, k5, k6), got {}",
                                        n));
}

std::vector<double> read_frequency_list(TableReader& r, const std::string& key) {
  std::vector<double> out;
  const toml::array* list = r.optional_array(key);
  if (!list) return out;
  if (list->empty() || list->size() > 16)
    throw InputError(r.loc(key), fmt::format("{} needs 1 to 16 frequencies, got {}", r.path(key), list->size()));
  for (size_t i = 0; i < list->size(); ++i) {
    auto v = number_of(*list->get(i));
    if (!v || !std::isfinite(*v) || !(*v >= 1e3 && *v <= 1e11))
      throw InputError(loc_of(*list->get(i)),
                       fmt::format("{}[{}] must be a frequency from 1e3 to 1e11 Hz", r.path(key), i));
    if (std::find(out.begin(), out.end(), *v) != out.end())
      throw InputError(loc_of(*list->get(i)), fmt::format("{}[{}]: {:g} Hz is listed twice", r.path(key), i, *v));
    out.push_back(*v);
  }
  return out;
}

// Reads the keys present in `r` over the values already in `s` (a preset's, or the defaults).
void read_sensor_keys(TableReader& r, SensorDesc& s) {
  read_plain_keys(r, s, sensor_keys());  // the keys scene_keys.cpp declares with their member
  if (auto res = r.optional_integers("resolution", 2, 1, 16384)) {
    s.width = static_cast<int>((*res)[0]);
    s.height = static_cast<int>((*res)[1]);
  }
  if (auto v = r.optional_number("fov_deg", {0.0, 180.0, true, true})) s.fov_deg = *v;
  if (auto v = r.optional_number("fx", Range::positive())) s.fx = v;
  if (auto v = r.optional_number("fy", Range::positive())) s.fy = v;
  if (auto v = r.optional_number("cx")) s.cx = v;
  if (auto v = r.optional_number("cy")) s.cy = v;
  read_distortion(r, s);
  if (r.has("modulation_frequencies_hz"))
    s.modulation_frequencies_hz = read_frequency_list(r, "modulation_frequencies_hz");
  if (const toml::array* table = r.optional_array("correlation_table")) {
    if (s.correlation != "table")
      throw InputError(r.loc("correlation_table"), "sensor.correlation_table needs correlation = \"table\"");
    if (table->size() < 3 || table->size() > 65536)
      throw InputError(r.loc("correlation_table"),
                       fmt::format("sensor.correlation_table needs 3 to 65536 values, got {}", table->size()));
    s.correlation_table.clear();
    for (size_t i = 0; i < table->size(); ++i) {
      auto v = number_of(*table->get(i));
      if (!v || !std::isfinite(*v))
        throw InputError(loc_of(*table->get(i)),
                         fmt::format("sensor.correlation_table[{}] must be a finite number", i));
      s.correlation_table.push_back(*v);
    }
    const auto [lo, hi] = std::minmax_element(s.correlation_table.begin(), s.correlation_table.end());
    if (!(*hi > *lo)) throw InputError(r.loc("correlation_table"), "sensor.correlation_table must not be constant");
  } else if (s.correlation == "table" && s.correlation_table.empty()) {
    throw InputError(r.loc("correlation"), "correlation = \"table\" needs sensor.correlation_table");
  }
  if (r.has("correlation_harmonics")) {
    if (s.correlation != "harmonics")
      throw InputError(r.loc("correlation_harmonics"),
                       "sensor.correlation_harmonics needs correlation = \"harmonics\"");
    s.correlation_harmonics = read_finite_list(r, "correlation_harmonics");
    if (s.correlation_harmonics.empty() || s.correlation_harmonics.size() > 1024)
      throw InputError(
          r.loc("correlation_harmonics"),
          fmt::format("sensor.correlation_harmonics needs 1 to 1024 values, got {}", s.correlation_harmonics.size()));
    if (std::all_of(s.correlation_harmonics.begin(), s.correlation_harmonics.end(), [](double h) { return h == 0; }))
      throw InputError(r.loc("correlation_harmonics"), "sensor.correlation_harmonics must not all be 0");
  } else if (s.correlation == "harmonics" && s.correlation_harmonics.empty()) {
    throw InputError(r.loc("correlation"), "correlation = \"harmonics\" needs sensor.correlation_harmonics");
  }
  for (const char* key : {"light_duty_cycle", "light_rise_time_s", "light_fall_time_s"})
    if (r.has(key) && s.correlation != "square")
      throw InputError(r.loc(key),
                       fmt::format("sensor.{} shapes square-wave light: it needs correlation = \"square\"", key));
  // An ideal square gate reaches C_d = 2/pi against sine light and full contrast against square
  // light (C_d pi/2 at the correlation's peak, docs/physics.md): a larger C_d would drive tap B
  // negative.
  if (s.correlation == "square" && s.demodulation_contrast > 2 / M_PI + 1e-9)
    throw InputError(r.loc(r.has("demodulation_contrast") ? "demodulation_contrast" : "correlation"),
                     fmt::format("sensor.demodulation_contrast {:g} with correlation = \"square\" is more than an "
                                 "ideal square gate (2/pi = 0.6366): square light would reach a contrast of {:.3g}",
                                 s.demodulation_contrast, s.demodulation_contrast * M_PI / 2));
  s.light_rise_time_s = r.number("light_rise_time_s", s.light_rise_time_s, Range::non_negative());
  s.light_fall_time_s = r.number("light_fall_time_s", s.light_fall_time_s, Range::non_negative());
  if (r.has("ambient_spectrum_nm")) s.ambient_spectrum_nm = read_finite_list(r, "ambient_spectrum_nm");
  if (r.has("ambient_spectrum_w_m2_nm")) s.ambient_spectrum_w_m2_nm = read_finite_list(r, "ambient_spectrum_w_m2_nm");
  s.ambient_blackbody_k = r.number("ambient_blackbody_k", s.ambient_blackbody_k, Range::positive());
  s.ambient_total_w_m2 = r.number("ambient_total_w_m2", s.ambient_total_w_m2, Range::non_negative());
}

// Ambient light from a spectrum (docs/physics.md, "Ambient light"): the in-band irradiance
// through the sensor's rectangular bandpass, in W/m^2 at the surfaces.
void derive_ambient(TableReader& r, SensorDesc& s, const std::function<SourceLoc(const std::string&)>& where) {
  const bool table = !s.ambient_spectrum_nm.empty() || !s.ambient_spectrum_w_m2_nm.empty();
  const bool blackbody = s.ambient_blackbody_k > 0 || s.ambient_total_w_m2 > 0;
  if (!table && !blackbody) return;
  const std::string key = table ? "ambient_spectrum_nm" : "ambient_blackbody_k";
  if (table && blackbody)
    throw InputError(where("ambient_blackbody_k"),
                     "give ambient light either as a table (ambient_spectrum_nm) or a blackbody, not both");
  if (r.has("ambient_w_m2"))
    throw InputError(r.loc("ambient_w_m2"),
                     "sensor.ambient_w_m2 is derived from the ambient spectrum here: give one or the other");
  if (!(s.bandpass_width_nm > 0))
    throw InputError(where(key),
                     "an ambient spectrum needs the sensor's bandpass: sensor.bandpass_width_nm (and "
                     "bandpass_centre_nm, else the illumination's wavelength)");
  const double centre = s.bandpass_centre_nm > 0 ? s.bandpass_centre_nm : s.wavelength_nm;
  if (centre - s.bandpass_width_nm / 2 <= 0)
    throw InputError(where("bandpass_width_nm"), "the bandpass reaches below 0 nm");
  if (table) {
    const auto& x = s.ambient_spectrum_nm;
    const auto& y = s.ambient_spectrum_w_m2_nm;
    if (x.size() != y.size() || x.size() < 2)
      throw InputError(where(key), fmt::format("sensor.ambient_spectrum_nm and ambient_spectrum_w_m2_nm need the same "
                                               "number of values, at least 2 (got {} and {})",
                                               x.size(), y.size()));
    for (size_t i = 0; i < x.size(); ++i) {
      if (i > 0 && !(x[i] > x[i - 1]))
        throw InputError(where("ambient_spectrum_nm"), "sensor.ambient_spectrum_nm must increase");
      if (y[i] < 0) throw InputError(where("ambient_spectrum_w_m2_nm"), "sensor.ambient_spectrum_w_m2_nm must be >= 0");
    }
  } else if (!(s.ambient_blackbody_k > 0) || !r.has("ambient_total_w_m2")) {
    throw InputError(where(key),
                     "a blackbody ambient needs sensor.ambient_blackbody_k and ambient_total_w_m2 (its "
                     "irradiance over all wavelengths)");
  }
  const double in_band = in_band_ambient(s).irradiance_w_m2;
  s.ambient_w_m2 = in_band;
}

// The illumination must pass the sensor's own filter.
void check_bandpass(const SensorDesc& s, const std::function<SourceLoc(const std::string&)>& where) {
  if (!(s.bandpass_width_nm > 0)) return;
  const double centre = s.bandpass_centre_nm > 0 ? s.bandpass_centre_nm : s.wavelength_nm;
  if (std::abs(s.wavelength_nm - centre) > s.bandpass_width_nm / 2)
    throw InputError(where("bandpass_centre_nm"),
                     fmt::format("the illumination's {:g} nm is outside the sensor's bandpass ({:g} to {:g} nm): the "
                                 "pixel would see none of its own light",
                                 s.wavelength_nm, centre - s.bandpass_width_nm / 2, centre + s.bandpass_width_nm / 2));
}

void read_sensor(TableReader& r, SensorDesc& s) {
  // A preset is read first, as a [sensor] table of its own; the scene's keys then override it.
  std::set<std::string> preset_keys;
  if (r.has("preset")) {
    s.preset = r.string("preset", "", sensor_preset_names());
    toml::table preset = toml::parse(find_sensor_preset(s.preset)->toml, "preset " + s.preset);
    if (std::any_of(kOpticsKeys.begin(), kOpticsKeys.end(), [&](const std::string& k) { return r.has(k); }))
      for (const auto& k : kOpticsKeys) preset.erase(k);
    if (r.has("modulation_frequency_hz")) preset.erase("modulation_frequencies_hz");
    if (r.has("modulation_frequencies_hz")) preset.erase("modulation_frequency_hz");
    std::map<std::string, SourceLoc> preset_locations;  // errors point at the scene's `preset` key
    TableReader pr(preset, "sensor", r.loc("preset"), preset_locations);
    read_sensor_keys(pr, s);
    pr.finish();
    for (const auto& [key, value] : preset) preset_keys.insert(std::string(key.str()));
  }
  read_sensor_keys(r, s);
  r.finish();
  const auto given = [&](const std::string& key) { return r.has(key) || preset_keys.count(key) > 0; };
  const auto where = [&](const std::string& key) {
    return r.has(key) || !r.has("preset") ? r.loc(key) : r.loc("preset");
  };
  // A check that involves several keys points at the one an override set (the one to mend
  // when the file was fine before), else at `otherwise`.
  const auto where_of = [&](std::initializer_list<const char*> keys, const std::string& otherwise) {
    for (const char* key : keys)
      if (r.has(key) && r.loc(key).is_override()) return r.loc(key);
    return where(otherwise);
  };
  if (given("fx") != given("fy"))
    throw InputError(where(given("fx") ? "fx" : "fy"), "sensor.fx and sensor.fy must be given together");
  if (given("fx") && given("fov_deg"))
    throw InputError(where_of({"fov_deg", "fx", "fy"}, "fov_deg"),
                     "give either sensor.fov_deg or sensor.fx/fy, not both");
  if (r.has("modulation_frequency_hz") && r.has("modulation_frequencies_hz"))
    throw InputError(r.loc("modulation_frequencies_hz"),
                     "give either sensor.modulation_frequency_hz or sensor.modulation_frequencies_hz, not both");
  const bool fov = given("fov_deg");
  derive_ambient(r, s, where);
  check_bandpass(s, where);

  // Optics have one source of truth (docs/scene-format.md, "Optics"): the focal lengths in
  // pixels, from fov_deg or fx/fy, or from focal_length_mm / pixel_pitch_um when only those
  // are given. Given both ways, they must agree; otherwise the focal length follows.
  const double pitch_m = s.pixel_pitch_um * 1e-6;
  const bool focal_given = given("focal_length_mm");
  if (focal_given && !fov && !s.fx) {
    s.fx_from_focal_length = true;
  } else {
    const double fx = s.fx ? *s.fx : s.width / (2.0 * std::tan(s.fov_deg * M_PI / 360.0));
    const double fy = s.fy ? *s.fy : fx;
    const double from_focal = s.focal_length_mm * 1e-3 / pitch_m;
    if (focal_given) {
      for (const double f : {fx, fy})
        if (std::abs(from_focal - f) > 0.01 * f)
          throw InputError(
              where("focal_length_mm"),
              fmt::format("sensor.focal_length_mm / sensor.pixel_pitch_um give a focal length of {:.1f} px, "
                          "but sensor.{} gives {:.1f} px: they must agree within 1% (or give only one "
                          "of them)",
                          from_focal, s.fx ? "fx" : "fov_deg", f));
    } else {
      s.focal_length_mm = std::sqrt(fx * fy) * pitch_m * 1e3;
    }
  }
  // An aperture not given follows the focal length at f/1.4 (4.9 mm for the default camera),
  // so that a pixel's signal does not change with the resolution alone.
  if (!given("aperture_mm")) s.aperture_mm = s.focal_length_mm / kDefaultFNumber;

  // The timer unit: all phase images of a frame must fit into the frame period.
  const size_t frequencies = std::max<size_t>(1, s.modulation_frequencies_hz.size());
  const double images = double(frequencies) * s.phases;
  const double busy_s = images * (s.exposure_time_s + s.readout_time_s);
  const double period_s = 1.0 / s.frame_rate_hz;
  if (busy_s > period_s * (1.0 + 1e-12))
    throw InputError(
        where_of({"exposure_time_s", "readout_time_s", "frame_rate_hz", "phases", "modulation_frequencies_hz"},
                 r.has("exposure_time_s") || !given("frame_rate_hz") ? "exposure_time_s" : "frame_rate_hz"),
        fmt::format("the schedule does not fit the frame period: {} phase images x ({:g} s exposure + "
                    "{:g} s readout) = {:g} s, but 1 / frame_rate_hz = {:g} s",
                    images, s.exposure_time_s, s.readout_time_s, busy_s, period_s));
}

// Shaped square-wave light: its edges must fit within the on and the off time at every
// frequency the schedule uses.
void check_light_edges(const SceneDesc& scene) {
  const SensorDesc& s = scene.sensor;
  if (s.light_rise_time_s == 0 && s.light_fall_time_s == 0) return;
  std::vector<double> frequencies{s.modulation_frequency_hz};
  for (const auto& e : scene.exposures) frequencies.push_back(e.modulation_frequency_hz);
  for (const double f : frequencies) {
    const double edges = 0.5 * (s.light_rise_time_s + s.light_fall_time_s) * f;  // in periods
    if (edges > std::min(s.light_duty_cycle, 1 - s.light_duty_cycle) * (1 + 1e-12))
      throw InputError(
          scene.loc(s.light_rise_time_s > 0 ? "sensor.light_rise_time_s" : "sensor.light_fall_time_s"),
          fmt::format("the light's edges ({:g} s rise, {:g} s fall) do not fit its on and off times at {:g} "
                      "Hz (duty cycle {:g}): (rise + fall) / 2 must be at most min(duty, 1 - duty) / f",
                      s.light_rise_time_s, s.light_fall_time_s, f, s.light_duty_cycle));
  }
}

// An extended emitter as point lights: a disc across the light's direction, sampled by a
// Vogel spiral (point i at radius R sqrt((i + 1/2) / N), turned by the golden angle), each with
// 1/N of the power and the light's own direction, profile and keys (shifted with it).
std::vector<LightDesc> emitter_points(const LightDesc& light, int table_index) {
  const Eigen::Vector3d axis =
      light.direction ? Eigen::Vector3d((*light.direction)[0], (*light.direction)[1], (*light.direction)[2])
                      : Eigen::Vector3d(0, 0, -1);
  const Eigen::Vector3d helper = std::abs(axis.y()) < 0.9 ? Eigen::Vector3d(0, 1, 0) : Eigen::Vector3d(1, 0, 0);
  const Eigen::Vector3d u = axis.cross(helper).normalized(), v = axis.cross(u);
  const int n = light.emitter_points;
  const double golden = M_PI * (3 - std::sqrt(5.0));
  std::vector<LightDesc> out;
  for (int i = 0; i < n; ++i) {
    const double radius = light.emitter_radius_m * std::sqrt((i + 0.5) / n), angle = i * golden;
    const Eigen::Vector3d shift = radius * (std::cos(angle) * u + std::sin(angle) * v);
    LightDesc p = light;
    p.power_w = light.power_w / n;
    p.emitter_of = table_index;
    p.offset = {light.offset[0] + shift.x(), light.offset[1] + shift.y(), light.offset[2] + shift.z()};
    for (PoseKey& k : p.keys)
      if (k.position)
        *k.position = {(*k.position)[0] + shift.x(), (*k.position)[1] + shift.y(), (*k.position)[2] + shift.z()};
    out.push_back(std::move(p));
  }
  return out;
}

// `modulation_frequencies_hz`: `phases` equally spaced images at each frequency, in the order
// given, back to back as the sensor's own schedule lays out one frequency's images.
std::vector<ExposureDesc> frequency_schedule(const SensorDesc& s) {
  std::vector<ExposureDesc> out;
  for (const double f : s.modulation_frequencies_hz)
    for (int i = 0; i < s.phases; ++i) {
      ExposureDesc e;
      e.modulation_frequency_hz = f;
      e.phase_offset_deg = 360.0 * i / s.phases;
      e.start_s = double(out.size()) * (s.exposure_time_s + s.readout_time_s);
      e.duration_s = s.exposure_time_s;
      out.push_back(e);
    }
  return out;
}

void read_sampling(TableReader& r, SamplingDesc& s) {
  read_plain_keys(r, s, sampling_keys());  // the keys scene_keys.cpp declares with their member
  if (s.spatial * s.spatial * s.lens * s.lens > 4096)
    throw InputError(r.loc("lens"), fmt::format("sampling: spatial^2 x lens^2 = {} rays per pixel is more than 4096",
                                                s.spatial * s.spatial * s.lens * s.lens));
  std::string weights = r.string("weights", "box", {"box", "gaussian", "matrix"});
  s.weights = weights == "box"        ? SampleWeights::box
              : weights == "gaussian" ? SampleWeights::gaussian
                                      : SampleWeights::matrix;
  if (const toml::array* rows = r.optional_array("weight_matrix")) {
    if (s.weights != SampleWeights::matrix)
      throw InputError(r.loc("weight_matrix"), "sampling.weight_matrix needs weights = \"matrix\"");
    if (int(rows->size()) != s.spatial)
      throw InputError(
          r.loc("weight_matrix"),
          fmt::format("sampling.weight_matrix needs {} rows (sampling.spatial), got {}", s.spatial, rows->size()));
    for (size_t j = 0; j < rows->size(); ++j) {
      const toml::node& row = *rows->get(j);
      auto a = row.as_array();
      if (!a || int(a->size()) != s.spatial)
        throw InputError(loc_of(row),
                         fmt::format("sampling.weight_matrix[{}] must be an array of {} numbers", j, s.spatial));
      for (size_t i = 0; i < a->size(); ++i) {
        auto v = number_of(*a->get(i));
        if (!v || !std::isfinite(*v) || *v < 0)
          throw InputError(loc_of(*a->get(i)),
                           fmt::format("sampling.weight_matrix[{}][{}] must be a finite number >= 0", j, i));
        s.weight_matrix.push_back(*v);
      }
    }
    double sum = 0;
    for (double w : s.weight_matrix) sum += w;
    if (!(sum > 0)) throw InputError(r.loc("weight_matrix"), "sampling.weight_matrix must not be all zero");
  } else if (s.weights == SampleWeights::matrix) {
    throw InputError(r.loc("weights"), "weights = \"matrix\" needs sampling.weight_matrix");
  }
  s.renderer = r.string("renderer", s.renderer);  // a registered one: checked when the renderer is made
  r.finish();
}

void read_transient(TableReader& r, TransientDesc& t) {
  read_plain_keys(r, t, transient_keys());
  r.finish();
}

// The object's material and its keys. Which materials there are and which keys each takes is
// the renderer's knowledge: check_object_materials (tof/render/material.h) checks them when the
// scene is built. "model" (the model file's own materials) is the description's own.
void read_material(TableReader& r, ObjectDesc& o) {
  o.material = r.string("material", "diffuse");
  if (o.material == kMaterialFromModel) {
    for (const char* key : {"specular", "roughness"})
      if (r.has(key))
        throw InputError(r.loc(key),
                         fmt::format("object '{}': material \"model\" takes {} from the model file", o.name, key));
    if (o.shape != BuiltinShape::none)
      throw InputError(r.loc("material"), fmt::format("object '{}': material \"model\" needs a model file", o.name));
    return;
  }
  o.specular = r.optional_number("specular", Range::unit());
  o.roughness = r.optional_number("roughness", {1e-3, 1.0, false, false});
}

FromModel read_from_model(TableReader& r, const std::string& owner, std::map<std::string, SourceLoc>& locs) {
  const toml::node* n = r.node("from_model");
  const toml::table* t = n->as_table();
  if (!t)
    throw InputError(loc_of(*n),
                     fmt::format("{}.from_model must be a table {{ object = \"...\", name = \"...\" }}", owner));
  TableReader fr(*t, owner + ".from_model", loc_of(*n), locs);
  FromModel from;
  from.object = fr.string("object", "");
  if (from.object.empty())
    throw InputError(loc_of(*n),
                     fmt::format("{}.from_model needs object = \"...\" (an [[object]] with a file)", owner));
  from.name = fr.string("name", "");
  fr.finish();
  return from;
}

void read_camera(TableReader& r, CameraDesc& c, std::map<std::string, SourceLoc>& locs) {
  if (r.has("from_model")) {
    const FromModel from = read_from_model(r, "camera", locs);
    for (const char* key : {"position", "look_at", "orientation", "keys"})
      if (r.has(key))
        throw InputError(r.loc(key),
                         fmt::format("camera.{} and camera.from_model both place the camera: give one", key));
    c.from_model = from;
  }
  if (auto p = r.optional_numbers("position", 3, Range::coordinate())) c.position = to_vec3(*p);
  if (auto p = r.optional_numbers("look_at", 3, Range::coordinate())) c.look_at = to_vec3(*p);
  if (auto p = r.optional_numbers("up", 3)) c.up = to_vec3(*p);
  if (auto o = r.node("orientation")) {
    if (r.has("look_at")) throw InputError(r.loc("orientation"), "camera: give look_at or orientation, not both");
    c.orientation = read_axis_angle(*o, "camera.orientation", locs);
  }
  c.interpolation = read_interpolation(r);
  c.rotation_interpolation = read_rotation_interpolation(r);
  c.loop = r.boolean("loop", false);
  c.keys = read_keys(r, KeyOwner::camera, locs);
  check_not_replaced_by_keys(r, "position", c.keys, [](const PoseKey& k) { return k.position.has_value(); });
  check_not_replaced_by_keys(r, "look_at", c.keys,
                             [](const PoseKey& k) { return k.look_at.has_value() || k.orientation.has_value(); });
  r.finish();
  // Every pose built from look_at must be well defined: the static one and each key's.
  auto check_view = [](const Vec3d& position, const Vec3d& look_at, const Vec3d& up, const SourceLoc& where,
                       const std::string& what) {
    Vec3d f{look_at[0] - position[0], look_at[1] - position[1], look_at[2] - position[2]};
    double fl = std::sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
    if (fl < 1e-12) throw InputError(where, what + ": look_at must differ from the position");
    Vec3d cr{f[1] * up[2] - f[2] * up[1], f[2] * up[0] - f[0] * up[2], f[0] * up[1] - f[1] * up[0]};
    if (std::sqrt(cr[0] * cr[0] + cr[1] * cr[1] + cr[2] * cr[2]) < 1e-9 * fl)
      throw InputError(where, what + ": up must not be parallel to the viewing direction");
  };
  // The error points at whichever of the three keys came from --set, as that is the one to mend.
  SourceLoc view_loc = r.loc("look_at");
  for (const char* key : {"position", "look_at", "up"})
    if (r.has(key) && r.loc(key).is_override()) view_loc = r.loc(key);
  if (!c.orientation) check_view(c.position, c.look_at, c.up, view_loc, "camera");
  for (size_t i = 0; i < c.keys.size(); ++i) {
    const PoseKey& k = c.keys[i];
    if (k.orientation || (c.orientation && !k.look_at)) continue;
    check_view(k.position.value_or(c.position), k.look_at.value_or(c.look_at), k.up.value_or(c.up),
               locs[fmt::format("camera.keys.{}.time_s", i)], fmt::format("camera.keys.{}", i));
  }
}

// light.profile: a list (one value per polar angle) or a list of rows (per polar angle, one
// value per azimuth), row-major.
std::vector<double> read_profile_values(TableReader& r, size_t& columns) {
  std::vector<double> out;
  columns = 0;
  const toml::array* list = r.optional_array("profile");
  if (!list) return out;
  for (size_t i = 0; i < list->size(); ++i) {
    const toml::node& n = *list->get(i);
    if (const toml::array* row = n.as_array()) {
      if (i > 0 && columns != row->size())
        throw InputError(loc_of(n), fmt::format("{}[{}] has {} values, the first row {}", r.path("profile"), i,
                                                row->size(), columns));
      columns = row->size();
      for (size_t j = 0; j < row->size(); ++j) {
        auto v = number_of(*row->get(j));
        if (!v || !std::isfinite(*v))
          throw InputError(loc_of(*row->get(j)),
                           fmt::format("{}[{}][{}] must be a finite number", r.path("profile"), i, j));
        out.push_back(*v);
      }
    } else {
      auto v = number_of(n);
      if (!v || !std::isfinite(*v) || columns > 0)
        throw InputError(
            loc_of(n), fmt::format("{}[{}] must be a number (or every entry a row of numbers)", r.path("profile"), i));
      out.push_back(*v);
    }
  }
  return out;
}

// `[[light]] from_model`: the file gives the place, the axis and the cone; the table only the power.
LightDesc read_light_from_model(TableReader& r, std::map<std::string, SourceLoc>& locs) {
  LightDesc l;
  l.from_model = read_from_model(r, r.prefix(), locs);
  l.world = true;
  if (r.has("power_w") && r.has("power_w_per_intensity"))
    throw InputError(r.loc("power_w_per_intensity"),
                     "give a light from a model either power_w or power_w_per_intensity");
  l.power_w = r.number("power_w", l.power_w, Range{0.0, 1e9, false, false});
  l.power_w_per_intensity = r.optional_number("power_w_per_intensity", Range{0.0, 1e9, false, false});
  for (const char* key :
       {"frame", "position", "offset", "direction", "up", "cone_deg", "profile", "profile_theta_deg", "profile_phi_deg",
        "profile_file", "emitter_radius_m", "emitter_points", "keys", "interpolation", "loop"})
    if (r.has(key))
      throw InputError(r.loc(key),
                       fmt::format("{}: a light from a model file takes its place, axis, cone and motion from "
                                   "the file (and its object); only power_w or power_w_per_intensity go with it",
                                   r.path(key)));
  r.finish();
  return l;
}

LightDesc read_light(TableReader& r, const std::string& directory, std::map<std::string, SourceLoc>& locs) {
  if (r.has("from_model")) return read_light_from_model(r, locs);
  if (r.has("power_w_per_intensity"))
    throw InputError(r.loc("power_w_per_intensity"),
                     fmt::format("{} scales a model file's light intensities: it goes with from_model (a light of its "
                                 "own takes power_w)",
                                 r.path("power_w_per_intensity")));
  LightDesc l;
  l.world = r.string("frame", "rig", {"rig", "world"}) == "world";
  if (l.world) {
    if (r.has("offset")) throw InputError(r.loc("offset"), "a light with frame = \"world\" takes position, not offset");
    if (auto p = r.optional_numbers("position", 3, Range::coordinate()))
      l.offset = to_vec3(*p);
    else
      throw InputError(r.table_loc(), "a light with frame = \"world\" needs position = [x, y, z] (metres, world)");
  } else {
    if (r.has("position"))
      throw InputError(r.loc("position"),
                       "a light on the rig takes offset (rig frame); position is for frame = \"world\"");
    if (auto p = r.optional_numbers("offset", 3, Range::coordinate())) l.offset = to_vec3(*p);
  }
  l.power_w = r.number("power_w", l.power_w, Range{0.0, 1e9, false, false});
  l.cone_deg = r.optional_number("cone_deg", {0.0, 360.0, true, false});
  auto unit = [&](const char* key) -> std::optional<Vec3d> {
    auto v = r.optional_numbers(key, 3);
    if (!v) return std::nullopt;
    const double norm = std::sqrt((*v)[0] * (*v)[0] + (*v)[1] * (*v)[1] + (*v)[2] * (*v)[2]);
    if (!(norm > 0)) throw InputError(r.loc(key), fmt::format("{} must not be the zero vector", r.path(key)));
    return Vec3d{(*v)[0] / norm, (*v)[1] / norm, (*v)[2] / norm};
  };
  l.direction = unit("direction");
  l.up = unit("up");
  // The profile: a table (profile_theta_deg, optional profile_phi_deg, profile) or an .npy file
  // of rows per polar angle and columns per azimuth (profile_file).
  l.profile_theta_deg = read_finite_list(r, "profile_theta_deg");
  l.profile_phi_deg = read_finite_list(r, "profile_phi_deg");
  size_t columns = 0;
  l.profile_values = read_profile_values(r, columns);
  if (auto file = r.optional_string("profile_file")) {
    if (r.has("profile"))
      throw InputError(r.loc("profile_file"), "give either light.profile or light.profile_file, not both");
    l.profile_file = *file;
    fs::path path(*file);
    if (path.is_relative()) path = fs::path(directory) / path;
    std::string bytes;
    try {
      bytes = read_file_bytes(path.string());
    } catch (const std::exception& e) {
      throw InputError(r.loc("profile_file"), e.what());
    }
    try {
      NpyMatrix m = decode_npy_matrix(bytes);
      l.profile_values = std::move(m.values);
      columns = size_t(m.columns);
      if (m.columns == 1) columns = 0;
    } catch (const std::exception& e) {
      throw InputError(r.loc("profile_file"), fmt::format("'{}': {}", path.string(), e.what()));
    }
  }
  const bool has_profile = !l.profile_values.empty() || r.has("profile_theta_deg") || r.has("profile_phi_deg");
  if (has_profile) {
    const std::string where = r.has("profile_file") ? "profile_file"
                              : r.has("profile")    ? "profile"
                                                    : "profile_theta_deg";
    if (l.cone_deg) throw InputError(r.loc("cone_deg"), "give a light either cone_deg or a profile, not both");
    if (l.profile_theta_deg.empty())
      throw InputError(r.loc(where), "a light's profile needs profile_theta_deg (polar angles from its axis)");
    if (l.profile_values.empty())
      throw InputError(r.loc(where), "a light's profile needs profile (or profile_file): its relative intensities");
    if (columns > 0 && l.profile_phi_deg.size() != columns)
      throw InputError(r.loc(where), fmt::format("the profile has {} azimuth columns, profile_phi_deg lists {}",
                                                 columns, l.profile_phi_deg.size()));
    if (columns == 0 && !l.profile_phi_deg.empty())
      throw InputError(r.loc("profile_phi_deg"), "profile_phi_deg needs a profile of rows (one value per azimuth)");
    try {
      l.profile = std::make_shared<LightProfile>(l.profile_theta_deg, l.profile_phi_deg, l.profile_values);
    } catch (const std::invalid_argument& e) {
      throw InputError(r.loc(where), fmt::format("{}: {}", r.path("profile"), e.what()));
    }
  }
  if (l.up && !l.profile) throw InputError(r.loc("up"), "light.up orients a profile: it needs one");
  if (l.world && (l.cone_deg || l.profile) && !l.direction)
    throw InputError(r.table_loc(), "a light with frame = \"world\" and a cone or profile needs direction = [x, y, z]");
  l.emitter_radius_m = r.number("emitter_radius_m", 0.0, {0.0, 10.0, false, false});
  if (r.has("emitter_points") && !r.has("emitter_radius_m"))
    throw InputError(r.loc("emitter_points"), "light.emitter_points needs emitter_radius_m");
  l.emitter_points = int(r.integer("emitter_points", l.emitter_radius_m > 0 ? 8 : 1, 2, 16));
  l.interpolation = read_interpolation(r);
  l.loop = r.boolean("loop", false);
  l.keys = read_keys(r, l.world ? KeyOwner::world_light : KeyOwner::light, locs);
  check_not_replaced_by_keys(r, l.world ? "position" : "offset", l.keys,
                             [](const PoseKey& k) { return k.position.has_value(); });
  r.finish();
  return l;
}

ObjectDesc read_object(TableReader& r, size_t index, const std::string& directory,
                       std::map<std::string, SourceLoc>& locs) {
  ObjectDesc o;
  o.name = r.string("name", fmt::format("object{}", index));
  if (o.name.empty()) throw InputError(r.loc("name"), "object name must not be empty");
  auto shape = r.optional_string("shape", {"plane", "box", "sphere"});
  auto file = r.optional_string("file");
  if (shape && file) throw InputError(r.loc("file"), fmt::format("object '{}': give shape or file, not both", o.name));
  if (!shape && !file)
    throw InputError(r.table_loc(), fmt::format("object '{}' needs a shape (plane, box, sphere) or a file", o.name));
  if (file) {
    if (file->empty()) throw InputError(r.loc("file"), "object file must not be empty");
    o.file = *file;
    fs::path p(*file);
    o.resolved_file = (p.is_absolute() ? p : fs::path(directory) / p).lexically_normal().string();
  }
  if (shape) {
    o.shape = *shape == "plane" ? BuiltinShape::plane : *shape == "box" ? BuiltinShape::box : BuiltinShape::sphere;
  }
  const bool takes_size = o.shape == BuiltinShape::plane || o.shape == BuiltinShape::box;
  if (r.has("size") && !takes_size)
    throw InputError(r.loc("size"), fmt::format("object '{}': size applies to a plane or a box{}", o.name,
                                                o.shape == BuiltinShape::sphere ? "; a sphere has radius" : ""));
  if (r.has("radius") && o.shape != BuiltinShape::sphere)
    throw InputError(r.loc("radius"), fmt::format("object '{}': radius applies to a sphere only", o.name));
  if (o.shape == BuiltinShape::plane) {
    o.size = {4.0, 4.0, 0.0};
    if (auto sz = r.optional_numbers("size", 2, Range::extent())) o.size = {(*sz)[0], (*sz)[1], 0.0};
  } else if (o.shape == BuiltinShape::box) {
    if (auto sz = r.optional_numbers("size", 3, Range::extent())) o.size = to_vec3(*sz);
  } else if (o.shape == BuiltinShape::sphere) {
    o.radius = r.number("radius", o.radius, Range::extent());
  }
  if (auto p = r.optional_numbers("position", 3, Range::coordinate())) o.position = to_vec3(*p);
  if (auto n = r.node("orientation")) o.orientation = read_axis_angle(*n, r.path("orientation"), locs);
  if (auto s = read_scale(r)) o.scale = *s;
  o.nir_reflectivity = r.optional_number("nir_reflectivity", Range::unit());
  read_material(r, o);
  o.interpolation = read_interpolation(r);
  o.rotation_interpolation = read_rotation_interpolation(r);
  o.loop = r.boolean("loop", false);
  o.keys = read_keys(r, KeyOwner::object, locs);
  check_not_replaced_by_keys(r, "position", o.keys, [](const PoseKey& k) { return k.position.has_value(); });
  check_not_replaced_by_keys(r, "orientation", o.keys, [](const PoseKey& k) { return k.orientation.has_value(); });
  check_not_replaced_by_keys(r, "scale", o.keys, [](const PoseKey& k) { return k.scale.has_value(); });
  r.finish();
  return o;
}

std::optional<ParameterValue> scalar_value(const toml::node& n) {
  if (auto b = n.as_boolean()) return ParameterValue{b->get()};
  if (auto s = n.as_string()) return ParameterValue{s->get()};
  if (auto v = number_of(n)) return ParameterValue{*v};
  return std::nullopt;
}

void read_parameters(const toml::table& t, SceneDesc& scene) {
  for (auto&& [k, v] : t) {
    std::string key(k.str());
    auto value = scalar_value(v);
    if (!value)
      throw InputError(loc_of(v),
                       fmt::format("parameters.{} must be a number, boolean or string, got {}", key, describe_type(v)));
    if (auto d = std::get_if<double>(&*value)) require_finite(*d, loc_of(v), "parameters." + key);
    scene.parameters[key] = *value;
    scene.locations["parameters." + key] = loc_of(v);
  }
}

StageDesc read_stage(const toml::table& t, size_t index, SceneDesc& scene) {
  StageDesc stage;
  stage.loc = loc_of(t);
  const std::string prefix = fmt::format("pipeline.{}", index);
  for (auto&& [k, v] : t) {
    std::string key(k.str());
    auto value = scalar_value(v);
    if (!value)
      throw InputError(loc_of(v),
                       fmt::format("{}.{} must be a number, boolean or string, got {}", prefix, key, describe_type(v)));
    if (auto d = std::get_if<double>(&*value)) require_finite(*d, loc_of(v), prefix + "." + key);
    scene.locations[prefix + "." + key] = loc_of(v);
    if (key == "stage") {
      auto s = std::get_if<std::string>(&*value);
      if (!s || s->empty()) throw InputError(loc_of(v), fmt::format("{}.stage must be a stage name", prefix));
      stage.stage = *s;
    } else if (key == "name") {
      auto s = std::get_if<std::string>(&*value);
      if (!s || s->empty()) throw InputError(loc_of(v), fmt::format("{}.name must be a non-empty string", prefix));
      stage.name = *s;
    } else {
      stage.values[key] = *value;
      stage.value_locations[key] = loc_of(v);
    }
  }
  // A Python stage names its function; its stage is "python:module:function".
  if (auto it = stage.values.find("python"); it != stage.values.end()) {
    const auto* spec = std::get_if<std::string>(&it->second);
    if (!spec)
      throw InputError(stage.value_locations.at("python"),
                       fmt::format("{}.python must be \"module:function\"", prefix));
    if (!stage.stage.empty())
      throw InputError(scene.locations[prefix + ".stage"],
                       fmt::format("{}: give stage = \"NAME\" or python = \"module:function\", not both", prefix));
    stage.stage = python_stage_name(*spec);
  }
  if (stage.stage.empty())
    throw InputError(stage.loc, fmt::format("{} needs stage = \"NAME\" (or python = \"module:function\")", prefix));
  return stage;
}

// Reads `[[name]]`: an array of tables. A single `[name]` table is accepted as one element.
template <class Fn>
void for_each_table(TableReader& root, const std::string& key, Fn&& fn) {
  const toml::node* n = root.node(key);
  if (!n) return;
  if (auto t = n->as_table()) {
    fn(*t, 0);
    return;
  }
  auto a = n->as_array();
  if (!a) throw InputError(loc_of(*n), fmt::format("{} must be written as [[{}]] tables", key, key));
  for (size_t i = 0; i < a->size(); ++i) {
    auto t = a->get(i)->as_table();
    if (!t) throw InputError(loc_of(*a->get(i)), fmt::format("{} must be written as [[{}]] tables", key, key));
    fn(*t, i);
  }
}

SceneDesc read_scene_tables(toml::table& root, const std::string& path, const std::vector<Override>& overrides) {
  SceneDesc scene;
  scene.path = path;
  scene.directory = fs::path(path).parent_path().string();
  if (scene.directory.empty()) scene.directory = ".";
  insert_preset_tables(root, overrides);  // a preset's illuminator and stage settings
  for (const auto& o : overrides) apply_override(root, o);
  scene.overrides = overrides;

  SourceLoc file_loc{path, 1, 1};
  TableReader r(root, "", file_loc, scene.locations);
  const toml::node* format = r.node("format");
  if (!format) throw InputError(file_loc, "the scene needs `format = 1` (the scene-file format version)");
  auto f = format->as_integer();
  if (!f || f->get() != 1) throw InputError(loc_of(*format), "unsupported format: this tofsim reads format = 1");

  auto section = [&](const std::string& key) -> std::optional<TableReader> {
    const toml::table* t = r.optional_table(key);
    if (!t) return std::nullopt;
    return TableReader(*t, key, loc_of(*t), scene.locations);
  };
  if (auto s = section("sensor")) {
    read_sensor(*s, scene.sensor);
  } else {
    const toml::table defaults;  // still check the default schedule
    TableReader d(defaults, "sensor", file_loc, scene.locations);
    read_sensor(d, scene.sensor);
  }
  if (auto s = section("sampling")) read_sampling(*s, scene.sampling);
  if (scene.sensor.depth_of_field && scene.sampling.spatial * scene.sampling.lens == 1)
    throw InputError(scene.loc("sensor.depth_of_field"),
                     "depth_of_field needs several rays per pixel: set sampling.lens (aperture samples per "
                     "spatial sample) or sampling.spatial above 1");
  if (auto s = section("sequence")) {
    read_plain_keys(*s, scene.sequence, sequence_keys());
    s->finish();
  }
  if (auto s = section("camera")) read_camera(*s, scene.camera, scene.locations);
  for_each_table(r, "light", [&](const toml::table& t, size_t i) {
    TableReader lr(t, fmt::format("light.{}", i), loc_of(t), scene.locations);
    if (i >= kMaxLights)
      throw InputError(loc_of(t), fmt::format("at most {} [[light]] tables: the renderer traces up to {} illuminators",
                                              kMaxLights, kMaxLights));
    LightDesc light = read_light(lr, scene.directory, scene.locations);
    light.table_index = int(i);
    if (light.emitter_radius_m > 0) {
      const std::vector<LightDesc> points = emitter_points(light, int(i));
      if (scene.lights.size() + points.size() > kMaxLights)
        throw InputError(lr.loc("emitter_points"),
                         fmt::format("light {}'s {} emitter points make {} illuminators: the renderer traces up to {}",
                                     i, points.size(), scene.lights.size() + points.size(), kMaxLights));
      scene.lights.insert(scene.lights.end(), points.begin(), points.end());
    } else {
      if (scene.lights.size() >= kMaxLights)
        throw InputError(loc_of(t),
                         fmt::format("at most {} illuminators: the renderer traces up to {}", kMaxLights, kMaxLights));
      scene.lights.push_back(std::move(light));
    }
  });
  if (scene.lights.empty()) scene.lights.push_back(LightDesc{});
  std::set<std::string> names;
  for_each_table(r, "object", [&](const toml::table& t, size_t i) {
    TableReader orr(t, fmt::format("object.{}", i), loc_of(t), scene.locations);
    ObjectDesc o = read_object(orr, i, scene.directory, scene.locations);
    if (!names.insert(o.name).second)
      throw InputError(orr.loc("name"), fmt::format("object name '{}' is used twice; names must be unique", o.name));
    scene.objects.push_back(std::move(o));
  });
  if (scene.objects.empty()) throw InputError(file_loc, "the scene needs at least one [[object]]");
  // A from_model names an object with a file (what the file holds is known when it loads).
  auto check_from_model = [&](const FromModel& from, const std::string& owner, const char* what) {
    const auto it = std::find_if(scene.objects.begin(), scene.objects.end(),
                                 [&](const ObjectDesc& o) { return o.name == from.object; });
    std::vector<std::string> names;
    for (const auto& o : scene.objects) names.push_back(o.name);
    const SourceLoc where = scene.loc(owner + ".from_model.object");
    if (it == scene.objects.end())
      throw InputError(where, fmt::format("{}.from_model: no object named '{}'{}", owner, from.object,
                                          did_you_mean(from.object, names)));
    if (it->shape != BuiltinShape::none)
      throw InputError(where, fmt::format("{}.from_model: object '{}' is a built-in shape; {} come from model files",
                                          owner, from.object, what));
  };
  if (scene.camera.from_model) check_from_model(*scene.camera.from_model, "camera", "cameras");
  for (const LightDesc& l : scene.lights)
    if (l.from_model) check_from_model(*l.from_model, fmt::format("light.{}", l.table_index), "lights");
  bool frequency_defaulted = false, duration_defaulted = false;  // some [[exposure]] takes the sensor's
  for_each_table(r, "exposure", [&](const toml::table& t, size_t i) {
    TableReader er(t, fmt::format("exposure.{}", i), loc_of(t), scene.locations);
    frequency_defaulted |= !er.has("modulation_frequency_hz");
    duration_defaulted |= !er.has("duration_s");
    ExposureDesc e;
    e.modulation_frequency_hz =
        er.number("modulation_frequency_hz", scene.sensor.modulation_frequency_hz, Range{1e3, 1e11, false, false});
    e.phase_offset_deg = er.number("phase_offset_deg", 0.0);
    e.start_s = er.number("start_s", 0.0, Range::non_negative());
    e.duration_s = er.number("duration_s", scene.sensor.exposure_time_s, Range::positive());
    er.finish();
    const double period = 1.0 / scene.sensor.frame_rate_hz;
    if (e.start_s + e.duration_s > period * (1 + 1e-12))
      throw InputError(er.table_loc(),
                       fmt::format("exposure {} ends at {:g} s, after the frame period 1 / frame_rate_hz = "
                                   "{:g} s",
                                   i, e.start_s + e.duration_s, period));
    if (!scene.exposures.empty()) {
      const ExposureDesc& prev = scene.exposures.back();
      if (e.start_s < prev.start_s + prev.duration_s * (1 - 1e-12))
        throw InputError(er.loc("start_s"),
                         fmt::format("exposure {} starts at {:g} s, before exposure {} ends ({:g} s): a "
                                     "pixel integrates one exposure at a time, in order",
                                     i, e.start_s, i - 1, prev.start_s + prev.duration_s));
    }
    scene.exposures.push_back(e);
  });
  if (!scene.sensor.modulation_frequencies_hz.empty()) {
    if (!scene.exposures.empty() && scene.locations.count("sensor.modulation_frequencies_hz"))
      throw InputError(scene.loc("sensor.modulation_frequencies_hz"),
                       "give either sensor.modulation_frequencies_hz or [[exposure]] tables, not both");
    if (scene.exposures.empty()) scene.exposures = frequency_schedule(scene.sensor);
  }
  // The [sensor] keys the schedule makes moot (meta.json and the viewer say so).
  if (!scene.exposures.empty()) {
    if (!scene.sensor.modulation_frequencies_hz.empty()) {
      scene.unused_by_schedule = {"sensor.modulation_frequency_hz"};
    } else {
      scene.unused_by_schedule = {"sensor.phases", "sensor.readout_time_s"};
      if (!frequency_defaulted) scene.unused_by_schedule.push_back("sensor.modulation_frequency_hz");
      if (!duration_defaulted) scene.unused_by_schedule.push_back("sensor.exposure_time_s");
    }
  }
  check_light_edges(scene);
  if (auto s = section("transient")) {
    scene.transient.emplace();
    read_transient(*s, *scene.transient);
  }
  for_each_table(r, "pipeline",
                 [&](const toml::table& t, size_t i) { scene.pipeline.push_back(read_stage(t, i, scene)); });
  scene.default_pipeline = r.boolean("default_pipeline", true);
  if (auto p = r.optional_table("parameters")) read_parameters(*p, scene);
  r.finish();
  return scene;
}

// Every error one pass over the file can find: the readers record those they can go on after
// (a key's type or range, unknown keys); one that stops the pass comes last.
SceneDesc read_scene(toml::table& root, const std::string& path, const std::vector<Override>& overrides) {
  ErrorCollector errors;
  std::optional<SceneDesc> scene;
  try {
    scene = read_scene_tables(root, path, overrides);
  } catch (const InputError& e) {
    errors.add(e);
  }
  errors.throw_if_any();
  return std::move(*scene);
}

SceneDesc parse_toml(std::string_view text, const std::string& path, const std::vector<Override>& overrides) {
  toml::table root;
  try {
    root = toml::parse(text, path);
  } catch (const toml::parse_error& e) {
    throw InputError(loc_of(e.source()), std::string(e.description()));
  }
  return read_scene(root, path, overrides);
}

}  // namespace

SceneDesc parse_scene_text(const std::string& text, const std::string& path, const std::vector<Override>& overrides) {
  return parse_toml(text, path, overrides);
}

std::string read_scene_text(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(SourceLoc{path}, "no such scene file");
  if (fs::is_directory(path, ec)) throw InputError(SourceLoc{path}, "is a directory, not a scene file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(SourceLoc{path}, "cannot open the scene file");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

SceneDesc parse_scene_file(const std::string& path, const std::vector<Override>& overrides) {
  return parse_toml(read_scene_text(path), path, overrides);
}

}  // namespace tof
