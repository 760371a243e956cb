// The [[light]] tables: placement, profile, extended emitters, edges of shaped light.
#include "scene_tables.h"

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

namespace tof::scene_tables {
namespace fs = std::filesystem;
namespace {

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
  l.frame = LightFrame::world;
  if (r.has("power_w") && r.has("power_w_per_intensity"))
    throw InputError(r.loc("power_w_per_intensity"),
                     "give a light from a model either power_w or power_w_per_intensity");
  // Every other key of the light's list is the file's to say (each row names one key).
  for (const KeyDecl<LightDesc>& k : light_keys()) {
    const std::string key = k.name();
    if (key != "from_model" && key != "power_w" && key != "power_w_per_intensity" && r.has(key))
      throw InputError(r.loc(key),
                       fmt::format("{}: a light from a model file takes its place, axis, cone and motion from "
                                   "the file (and its object); only power_w or power_w_per_intensity go with it",
                                   r.path(key)));
  }
  read_plain_keys(r, l, light_keys());  // power_w, power_w_per_intensity: the others were refused above
  r.finish();
  return l;
}

}  // namespace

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

LightDesc read_light(TableReader& r, const std::string& directory, std::map<std::string, SourceLoc>& locs) {
  if (r.has("from_model")) return read_light_from_model(r, locs);
  if (r.has("power_w_per_intensity"))
    throw InputError(r.loc("power_w_per_intensity"),
                     fmt::format("{} scales a model file's light intensities: it goes with from_model (a light of its "
                                 "own takes power_w)",
                                 r.path("power_w_per_intensity")));
  LightDesc l;
  // frame, power_w, cone_deg, emitter_radius_m, interpolation, loop (power_w_per_intensity was refused above)
  read_plain_keys(r, l, light_keys());
  if (l.world()) {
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
  if (l.world() && (l.cone_deg || l.profile) && !l.direction)
    throw InputError(r.table_loc(), "a light with frame = \"world\" and a cone or profile needs direction = [x, y, z]");
  if (r.has("emitter_points") && !r.has("emitter_radius_m"))
    throw InputError(r.loc("emitter_points"), "light.emitter_points needs emitter_radius_m");
  l.emitter_points = int(r.integer("emitter_points", l.emitter_radius_m > 0 ? 8 : 1, 2, 16));
  l.keys = read_keys(r, l.world() ? KeyOwner::world_light : KeyOwner::light, locs);
  check_not_replaced_by_keys(r, l.world() ? "position" : "offset", l.keys,
                             [](const PoseKey& k) { return k.position.has_value(); });
  r.finish();
  return l;
}

// Every [[light]] table (an extended emitter as its points), at most kMaxLights illuminators
// in all; the default light at the lens when there is none.
void read_light_tables(TableReader& r, SceneDesc& scene) {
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
}

}  // namespace tof::scene_tables
