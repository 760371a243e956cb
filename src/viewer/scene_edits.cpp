#include "tof/viewer/scene_edits.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <fmt/format.h>

#include "tof/io/atomic_file.h"

namespace tof {

SceneEdits::SceneEdits(std::string scene_path, std::vector<Override> initial) : path_(std::move(scene_path)) {
  for (auto& o : initial) set(o.key, o.value);
}

void SceneEdits::set(const std::string& key, const std::string& toml_value) {
  for (auto& o : overrides_)
    if (o.key == key) {
      o.value = toml_value;
      return;
    }
  overrides_.push_back({key, toml_value});
}

SceneDesc SceneEdits::scene() const { return parse_scene_file(path_, overrides_); }

void SceneEdits::save(const std::string& target_path) const {
  std::filesystem::path folder = std::filesystem::path(target_path).parent_path();
  if (folder.empty()) folder = ".";
  write_file_atomically(target_path, edited_scene_text(path_, overrides_, folder.string()));
}

std::string toml_number(double v) {
  // Shortest text that reads back to the same double; always a float in TOML.
  std::string s = fmt::format("{}", v);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

std::string toml_vector(const Vec3d& v) {
  return fmt::format("[{}, {}, {}]", toml_number(v[0]), toml_number(v[1]), toml_number(v[2]));
}

std::string toml_axis_angle(const AxisAngle& a) {
  return fmt::format("{{ axis = {}, angle_deg = {} }}", toml_vector(a.axis), toml_number(a.angle_deg));
}

std::string toml_keys_with(std::vector<PoseKey> keys, const PoseKey& key) {
  auto same = std::find_if(keys.begin(), keys.end(),
                           [&](const PoseKey& k) { return std::fabs(k.time_s - key.time_s) < 1e-12; });
  if (same != keys.end())
    *same = key;
  else
    keys.push_back(key);
  std::sort(keys.begin(), keys.end(), [](const PoseKey& a, const PoseKey& b) { return a.time_s < b.time_s; });
  std::vector<std::string> items;
  for (const PoseKey& k : keys) {
    std::vector<std::string> fields = {"time_s = " + toml_number(k.time_s)};
    if (k.position) fields.push_back("position = " + toml_vector(*k.position));
    if (k.orientation) fields.push_back("orientation = " + toml_axis_angle(*k.orientation));
    if (k.scale) fields.push_back("scale = " + toml_vector(*k.scale));
    if (k.look_at) fields.push_back("look_at = " + toml_vector(*k.look_at));
    if (k.up) fields.push_back("up = " + toml_vector(*k.up));
    items.push_back(fmt::format("{{ {} }}", fmt::join(fields, ", ")));
  }
  // (fmt rather than "[" + string: GCC 12 warns falsely on that, -Wrestrict, PR 105651)
  return fmt::format("[{}]", fmt::join(items, ", "));
}

}  // namespace tof
