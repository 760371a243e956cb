// The pose keys of objects, the camera and lights: orientation, scale, interpolation, keyframes.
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

}  // namespace tof::scene_tables
