#pragma once
// The readers of the scene's tables, one file per table (read_sensor.cpp, read_lights.cpp,
// read_objects.cpp, read_poses.cpp), called by read_scene_tables (scene_desc.cpp). Private to
// the scene module.
#include <algorithm>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <toml++/toml.h>

#include "tof/core/error.h"
#include "tof/scene/scene_desc.h"
#include "toml_reader.h"

namespace tof::scene_tables {

inline Vec3d to_vec3(const std::vector<double>& v) { return {v[0], v[1], v[2]}; }

enum class KeyOwner { object, camera, light, world_light };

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

// Calls fn(table, index) for each [[key]] table (a single [key] table is index 0).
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

// read_poses.cpp: orientation = { axis, angle_deg }, scale, key interpolation, [[...keys]].
AxisAngle read_axis_angle(const toml::node& n, const std::string& path, std::map<std::string, SourceLoc>& locs);

// scale = 2.0 or scale = [sx, sy, sz]
std::optional<Vec3d> read_scale(TableReader& r);

std::vector<PoseKey> read_keys(TableReader& owner, KeyOwner who, std::map<std::string, SourceLoc>& locs);

// read_sensor.cpp: [sensor] over its preset.

// The [[exposure]] tables, else sensor.modulation_frequencies_hz's schedule, into
// scene.exposures (after [sensor]); scene.unused_by_schedule.
void read_exposure_tables(TableReader& r, SceneDesc& scene);
void read_sensor(TableReader& r, SensorDesc& s);

// `modulation_frequencies_hz`: `phases` equally spaced images at each frequency, in the order
// given, back to back as the sensor's own schedule lays out one frequency's images.
std::vector<ExposureDesc> frequency_schedule(const SensorDesc& s);

std::vector<double> read_finite_list(TableReader& r, const std::string& key);

// read_lights.cpp: [[light]].

// Every [[light]] table into scene.lights (extended emitters as their points); the default light
// when there is none.
void read_light_tables(TableReader& r, SceneDesc& scene);
// Shaped square-wave light: its edges must fit within the on and the off time at every
// frequency the schedule uses.
void check_light_edges(const SceneDesc& scene);

// An extended emitter as point lights: a disc across the light's direction, sampled by a
// Vogel spiral (point i at radius R sqrt((i + 1/2) / N), turned by the golden angle), each with
// 1/N of the power and the light's own direction, profile and keys (shifted with it).
std::vector<LightDesc> emitter_points(const LightDesc& light, int table_index);

LightDesc read_light(TableReader& r, const std::string& directory, std::map<std::string, SourceLoc>& locs);

// read_objects.cpp: [[object]] and [camera], and from_model = { object, name } of both and lights.
FromModel read_from_model(TableReader& r, const std::string& owner, std::map<std::string, SourceLoc>& locs);

void read_camera(TableReader& r, CameraDesc& c, std::map<std::string, SourceLoc>& locs);

// Every [[object]] into scene.objects (names unique, at least one), then the camera's and
// lights' from_model checked against them (after [camera] and the lights).
void read_object_tables(TableReader& r, SceneDesc& scene);

ObjectDesc read_object(TableReader& r, size_t index, const std::string& directory,
                       std::map<std::string, SourceLoc>& locs);

}  // namespace tof::scene_tables
