// The [[object]] tables and [camera]: shapes and files, poses, materials, from_model.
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

// The object's material. Which materials there are and which keys each takes is the
// renderer's knowledge: the object's remaining numeric keys are kept as the material's
// (material_parameters, read last) and check_object_materials (tof/render/material.h) checks
// them against its declaration when the scene is built, as the pipeline checks a stage's.
// "model" (the model file's own materials) is the description's own.
void read_material(TableReader& r, ObjectDesc& o) {
  o.material = r.string("material", "diffuse");
  if (o.material == kMaterialFromModel && o.shape != BuiltinShape::none)
    throw InputError(r.loc("material"), fmt::format("object '{}': material \"model\" needs a model file", o.name));
}

}  // namespace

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
  read_plain_keys(r, c, camera_keys());  // position, look_at, up, interpolation, rotation_interpolation, loop
  if (auto o = r.node("orientation")) {
    if (r.has("look_at")) throw InputError(r.loc("orientation"), "camera: give look_at or orientation, not both");
    c.orientation = read_axis_angle(*o, "camera.orientation", locs);
  }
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

ObjectDesc read_object(TableReader& r, size_t index, const std::string& directory,
                       std::map<std::string, SourceLoc>& locs) {
  ObjectDesc o;
  o.name = r.string("name", fmt::format("object{}", index));
  if (o.name.empty()) throw InputError(r.loc("name"), "object name must not be empty");
  // The shape's words, BuiltinShape::none's (a model file: no `shape`) left out.
  const std::vector<std::string> shape_words(EnumWords<BuiltinShape>::names.begin() + 1,
                                             EnumWords<BuiltinShape>::names.end());
  auto shape = r.optional_string("shape", shape_words);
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
  if (shape)
    o.shape = BuiltinShape(1 + std::find(shape_words.begin(), shape_words.end(), *shape) - shape_words.begin());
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
  }
  // position, radius, nir_reflectivity, interpolation, rotation_interpolation, loop
  read_plain_keys(r, o, object_keys());
  if (auto n = r.node("orientation")) o.orientation = read_axis_angle(*n, r.path("orientation"), locs);
  if (auto s = read_scale(r)) o.scale = *s;
  read_material(r, o);
  o.keys = read_keys(r, KeyOwner::object, locs);
  check_not_replaced_by_keys(r, "position", o.keys, [](const PoseKey& k) { return k.position.has_value(); });
  check_not_replaced_by_keys(r, "orientation", o.keys, [](const PoseKey& k) { return k.orientation.has_value(); });
  check_not_replaced_by_keys(r, "scale", o.keys, [](const PoseKey& k) { return k.scale.has_value(); });
  o.material_parameters = r.remaining_numbers();
  r.finish();
  return o;
}

// Every [[object]] table (names unique, at least one), then the camera's and lights'
// from_model, which name an object with a file (what the file holds is known when it loads).
void read_object_tables(TableReader& r, SceneDesc& scene) {
  const SourceLoc file_loc{scene.path, 1, 1};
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
}

}  // namespace tof::scene_tables
