#include "tof/import/scene.h"

#include "tof/core/text.h"

#include <fmt/ranges.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <mutex>
#include <set>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <cmath>

#include "tof/core/error.h"
#include "tof/import/model_loader.h"
#include "tof/scene/light_profile.h"
#include "tof/import/shapes.h"
#include "tof/scene/tracks.h"

namespace tof {

size_t Scene::triangle_count() const {
  size_t n = 0;
  for (const auto& o : objects) n += o.model->triangle_count();
  return n;
}

namespace {

// The world frame of an anchored camera or light at a time, with the object's scale in it.
Eigen::Affine3d world_frame(const std::vector<SceneObject>& objects, const AnchoredPose& a, double time_s) {
  const SceneObject& object = objects.at(a.object);
  Eigen::Affine3d frame = object.track.at(time_s).matrix();
  if (a.anchor.animated >= 0)
    frame = frame * object.model->animation->anchor_frames(time_s).at(size_t(a.anchor.animated));
  return frame * a.anchor.frame;
}

// A frame without its scale: its axes made unit length.
Pose unscaled(const Eigen::Affine3d& frame) {
  Eigen::Matrix3d rotation = frame.linear();
  for (int c = 0; c < 3; ++c) rotation.col(c).normalize();
  Pose pose;
  pose.position = frame.translation();
  pose.orientation = Eigen::Quaterniond(rotation).normalized();
  return pose;
}

}  // namespace

Pose Scene::pose_of(const AnchoredPose& anchored, double time_s) const {
  const Eigen::Affine3d frame = world_frame(objects, anchored, time_s);
  // The last check before a model's camera or light reaches the tracer: whatever its file
  // says (a Viewpoint at 1e30 m, an animation key that is NaN), a ray origin must be finite
  // and within the 1e6 m single precision resolves.
  if (!frame.matrix().allFinite() || frame.translation().cwiseAbs().maxCoeff() > 1e6)
    throw InputError(SourceLoc{desc.objects.at(anchored.object).file},
                     fmt::format("object '{}': a camera or light its model file carries is at a non-finite place or "
                                 "beyond 1e6 m at t = {:g} s",
                                 desc.objects.at(anchored.object).name, time_s));
  return unscaled(frame);
}

std::shared_ptr<const Model> load_object_model(const SceneDesc& desc, size_t object_index) {
  const ObjectDesc& o = desc.objects.at(object_index);
  auto shape = [](Mesh mesh) {
    auto model = std::make_shared<Model>();
    model->static_mesh = std::move(mesh);
    return model;
  };
  switch (o.shape) {
    case BuiltinShape::plane:
      return shape(make_plane(o.size[0], o.size[1]));
    case BuiltinShape::box:
      return shape(make_box(o.size[0], o.size[1], o.size[2]));
    case BuiltinShape::sphere:
      return shape(make_sphere(o.radius));
    case BuiltinShape::none:
      break;
  }
  try {
    return std::make_shared<Model>(load_model(o.resolved_file));
  } catch (const Cancelled&) {
    throw;  // a stop request, not a problem of the file
  } catch (const InputError& e) {
    std::string detail = e.loc().empty() ? e.message() : e.loc().str() + ": " + e.message();
    throw InputError(desc.loc(fmt::format("object.{}.file", object_index)),
                     fmt::format("object '{}': cannot load '{}': {}", o.name, o.file, detail));
  } catch (const std::exception& e) {
    throw InputError(desc.loc(fmt::format("object.{}.file", object_index)),
                     fmt::format("object '{}': cannot load '{}': {}", o.name, o.file, e.what()));
  }
}

namespace {

// Model files already loaded by this process, while any scene still holds them: the viewer
// builds a new Simulator for every edit, and the models it reads are immutable. A file is
// read again when its size or modification time changed.
std::shared_ptr<const Model> shared_model_file(const SceneDesc& desc, size_t object_index) {
  namespace fs = std::filesystem;
  static std::mutex mutex;
  static std::map<std::string, std::pair<std::string, std::weak_ptr<const Model>>> loaded;  // path -> (stamp, model)
  std::error_code ec;
  const std::string path = fs::weakly_canonical(desc.objects[object_index].resolved_file, ec).string();
  const auto size = fs::file_size(path, ec);
  const auto time = fs::last_write_time(path, ec);
  const std::string stamp = ec ? "" : fmt::format("{}:{}", size, time.time_since_epoch().count());
  if (!stamp.empty()) {
    std::lock_guard lock(mutex);
    auto it = loaded.find(path);
    if (it != loaded.end() && it->second.first == stamp)
      if (auto model = it->second.second.lock()) return model;
  }
  std::shared_ptr<const Model> model = load_object_model(desc, object_index);
  if (!stamp.empty()) {
    std::lock_guard lock(mutex);
    loaded[path] = {stamp, model};
  }
  return model;
}

// The model's farthest vertex from its origin, over its static mesh and parts (parts in
// their own frames: an animation moves them within the same scene limits).
double model_reach_m(const Model& model) {
  double reach = 0;
  auto add = [&](const Mesh& mesh) {
    if (mesh.empty()) return;
    const auto [lo, hi] = mesh.bounds();
    reach = std::max({reach, double(lo.cwiseAbs().maxCoeff()), double(hi.cwiseAbs().maxCoeff())});
  };
  add(model.static_mesh);
  for (const Mesh& part : model.parts) add(part);
  return reach;
}

// Geometry beyond what single-precision tracing resolves is refused where it was written
// (the scene keys themselves are range-checked when read).
void check_reach(const SceneDesc& desc, size_t object_index, const Model& model) {
  const ObjectDesc& o = desc.objects[object_index];
  double scale = std::max({o.scale[0], o.scale[1], o.scale[2]});
  for (const PoseKey& k : o.keys)
    if (k.scale) scale = std::max({scale, (*k.scale)[0], (*k.scale)[1], (*k.scale)[2]});
  const double reach = model_reach_m(model) * scale;
  constexpr double kMaxReach_m = 1e6;
  if (!(reach <= kMaxReach_m)) {
    const bool from_file = o.shape == BuiltinShape::none;
    const std::string key = fmt::format(
        "object.{}.{}", object_index,
        desc.locations.count(fmt::format("object.{}.scale", object_index)) ? "scale" : (from_file ? "file" : "size"));
    throw InputError(desc.loc(key), fmt::format("object '{}' reaches {:g} m from its origin (its {} times scale {:g}); "
                                                "at most {:g} m can be traced",
                                                o.name, reach, from_file ? "model" : "shape", scale, kMaxReach_m));
  }
}

}  // namespace

namespace {

size_t object_index(const SceneDesc& desc, const std::string& name) {
  size_t index = 0;
  while (index < desc.objects.size() && desc.objects[index].name != name) ++index;
  return index;  // the scene reader made sure it is there
}

// `[camera] from_model`: the model's camera, carried by its object's pose (and the file's
// animation), is the scene's camera; the time-0 pose is written into the description (for
// meta.json). Its field of view sets the focal length unless the scene's [sensor] gives the
// optics (fov_deg, fx / fy, focal_length_mm, or a preset).
void place_camera_from_model(Scene& scene, std::set<const void*>& taken) {
  SceneDesc& desc = scene.desc;
  const FromModel& from = *desc.camera.from_model;
  const size_t index = object_index(desc, from.object);
  const Model& model = *scene.objects.at(index).model;
  std::vector<std::string> names;
  for (const ModelCamera& c : model.cameras) names.push_back(c.name);
  const ModelCamera* camera = nullptr;
  for (const ModelCamera& c : model.cameras)
    if (from.name.empty() || c.name == from.name) {
      camera = &c;
      break;
    }
  const SourceLoc where = desc.loc(from.name.empty() ? "camera.from_model.object" : "camera.from_model.name");
  if (!camera)
    throw InputError(
        where, model.cameras.empty()
                   ? fmt::format("camera.from_model: {} defines no camera", desc.objects[index].file)
                   : fmt::format("camera.from_model: no camera '{}' in {} (it has: {}){}", from.name,
                                 desc.objects[index].file, fmt::join(names, ", "), did_you_mean(from.name, names)));
  taken.insert(camera);
  scene.camera_anchor = AnchoredPose{index, camera->anchor};
  const Pose at_start = scene.pose_of(*scene.camera_anchor, 0.0);
  const Eigen::AngleAxisd axis_angle(at_start.orientation);
  desc.camera.position = {at_start.position.x(), at_start.position.y(), at_start.position.z()};
  desc.camera.orientation = AxisAngle{{axis_angle.axis().x(), axis_angle.axis().y(), axis_angle.axis().z()},
                                      axis_angle.angle() * 180.0 / M_PI};
  SensorDesc& s = desc.sensor;
  const bool optics_given = !s.preset.empty() || desc.locations.count("sensor.fov_deg") ||
                            desc.locations.count("sensor.fx") || desc.locations.count("sensor.focal_length_mm");
  if (camera->aspect_ratio > 0 && !desc.locations.count("sensor.resolution") && s.preset.empty()) {
    // The camera's own image shape: the default height, the width its aspect ratio gives.
    const int width = std::max(1, int(std::lround(s.height * camera->aspect_ratio)));
    if (width != s.width)
      spdlog::warn(
          "{}: sensor.resolution is not given: {}x{}, the camera's aspectRatio {:g} at the default height "
          "(give sensor.resolution to choose another)",
          where.str(), width, s.height, camera->aspect_ratio);
    s.width = width;
  }
  if (camera->fov_rad > 0 && !optics_given) {
    // The focal length in pixels that gives the camera's angle over its axis of the image.
    const bool vertical = camera->fov_is_smaller ? s.height <= s.width : camera->fov_vertical;
    const double f = (vertical ? s.height : s.width) / (2.0 * std::tan(camera->fov_rad / 2));
    s.fx = s.fy = f;
    s.fx_from_focal_length = false;
    s.focal_length_mm = f * s.pixel_pitch_um * 1e-3;
    if (!desc.locations.count("sensor.aperture_mm")) s.aperture_mm = s.focal_length_mm / 1.4;
  }
}

// A spot's emission as tofsim's: a hard cone where the file has no fall-off, else a profile
// of the format's fall-off between the inner and outer half angles.
void set_spot_emission(const ModelLight& m, LightDesc& l) {
  if (m.inner_rad >= m.outer_rad) {
    l.cone_deg = 2 * m.outer_rad * 180 / M_PI;
    return;
  }
  const double inner_deg = m.inner_rad * 180 / M_PI, outer_deg = m.outer_rad * 180 / M_PI;
  l.profile_theta_deg = {0.0};
  l.profile_values = {1.0};
  if (!m.falloff_in_cos_squared) {  // VRML97: linear in the angle, exact with its two ends
    if (inner_deg > 0) {
      l.profile_theta_deg.push_back(inner_deg);
      l.profile_values.push_back(1.0);
    }
    l.profile_theta_deg.push_back(outer_deg);
    l.profile_values.push_back(0.0);
  } else {  // glTF: (ramp in cos)^2, tabulated every 1/32 of the way
    const double cos_inner = std::cos(m.inner_rad), cos_outer = std::cos(m.outer_rad);
    const int steps = 32;
    for (int i = inner_deg > 0 ? 0 : 1; i <= steps; ++i) {
      const double theta_deg = inner_deg + (outer_deg - inner_deg) * i / steps;
      const double ramp =
          std::clamp((std::cos(theta_deg * M_PI / 180) - cos_outer) / (cos_inner - cos_outer), 0.0, 1.0);
      l.profile_theta_deg.push_back(theta_deg);
      l.profile_values.push_back(ramp * ramp);
    }
  }
  l.profile = std::make_shared<LightProfile>(l.profile_theta_deg, l.profile_phi_deg, l.profile_values);
}

// `[[light]] from_model`: each of the file's lights it names (or all of them) becomes a world
// light carried by its object; its time-0 place is written into the description.
void place_lights_from_models(Scene& scene, std::set<const void*>& taken) {
  SceneDesc& desc = scene.desc;
  std::vector<LightDesc> lights;
  std::vector<std::optional<AnchoredPose>> anchors;
  for (LightDesc& table : desc.lights) {
    if (!table.from_model) {
      lights.push_back(std::move(table));
      anchors.emplace_back();
      continue;
    }
    const FromModel& from = *table.from_model;
    const std::string key = fmt::format("light.{}.from_model", table.table_index);
    const size_t index = object_index(desc, from.object);
    const Model& model = *scene.objects.at(index).model;
    const std::string& file = desc.objects[index].file;
    std::vector<std::string> names;
    for (const ModelLight& m : model.lights) names.push_back(m.name);
    std::vector<const ModelLight*> chosen;
    for (const ModelLight& m : model.lights) {
      if (!from.name.empty() && m.name != from.name) continue;
      const char* unusable = m.type == ModelLight::Type::directional
                                 ? "a directional light (tofsim's illuminators are point sources)"
                             : !m.on ? "switched off (on FALSE)"
                                     : nullptr;
      if (unusable && !from.name.empty())
        throw InputError(desc.loc(key + ".name"),
                         fmt::format("{}: light '{}' in {} is {}", key, m.name, file, unusable));
      if (!unusable) chosen.push_back(&m);
    }
    if (chosen.empty())
      throw InputError(desc.loc(from.name.empty() ? key + ".object" : key + ".name"),
                       model.lights.empty() ? fmt::format("{}: {} defines no light", key, file)
                       : from.name.empty()  ? fmt::format("{}: {} has no light tofsim can use", key, file)
                                           : fmt::format("{}: no light '{}' in {} (it has: {}){}", key, from.name, file,
                                                         fmt::join(names, ", "), did_you_mean(from.name, names)));
    for (const ModelLight* m : chosen) {
      taken.insert(m);
      if (lights.size() >= kMaxLights)
        throw InputError(desc.loc(key + ".object"),
                         fmt::format("{}: the file's lights make more than {} illuminators, the most "
                                     "the renderer traces; name one with name = \"...\"",
                                     key, kMaxLights));
      LightDesc l = table;
      l.from_model_light = m->name;
      if (table.power_w_per_intensity) l.power_w = *table.power_w_per_intensity * m->intensity;
      const AnchoredPose anchor{index, m->anchor};
      const Pose at_start = scene.pose_of(anchor, 0.0);
      l.offset = {at_start.position.x(), at_start.position.y(), at_start.position.z()};
      if (m->type == ModelLight::Type::spot) {
        const Eigen::Vector3d axis = at_start.orientation * Eigen::Vector3d(0, 0, -1);
        l.direction = Vec3d{axis.x(), axis.y(), axis.z()};
        set_spot_emission(*m, l);
        // A file's intensity is the on-axis radiant intensity (glTF: candela) for points and
        // spots alike: a spot of the same intensity lights its axis as the point does, with the
        // point's power times the share of the sphere its profile covers (it only cuts and
        // shapes the cone).
        if (table.power_w_per_intensity) {
          const double solid_angle_sr =
              l.profile ? l.profile->integral_sr() : 2 * M_PI * (1 - std::cos(*l.cone_deg * M_PI / 360.0));
          l.power_w *= solid_angle_sr / (4 * M_PI);
        }
      }
      lights.push_back(std::move(l));
      anchors.push_back(anchor);
    }
  }
  desc.lights = std::move(lights);
  scene.light_anchors = std::move(anchors);
}

// The cameras and lights of each model file that no from_model took, one note per kind and
// file: nothing a file holds is dropped silently.
void note_cameras_and_lights_not_taken(const Scene& scene, const std::set<const void*>& taken) {
  std::set<const Model*> seen;
  for (size_t i = 0; i < scene.objects.size(); ++i) {
    const Model* model = scene.objects[i].model.get();
    if (!seen.insert(model).second) continue;
    const std::string& file = scene.desc.objects[i].file;
    std::vector<std::string> cameras, lights;
    for (const ModelCamera& c : model->cameras)
      if (!taken.count(&c)) cameras.push_back(fmt::format("'{}'", c.name));
    for (const ModelLight& l : model->lights)
      if (!taken.count(&l))
        lights.push_back(fmt::format("'{}'{}", l.name,
                                     l.type == ModelLight::Type::directional ? " (directional: not a point source)"
                                     : !l.on                                 ? " (switched off)"
                                                                             : ""));
    auto listed = [](const std::vector<std::string>& names) {
      const size_t shown = std::min<size_t>(names.size(), 5);
      std::string out = fmt::format("{}", fmt::join(names.begin(), names.begin() + long(shown), ", "));
      if (names.size() > shown) out += fmt::format(" and {} more", names.size() - shown);
      return out;
    };
    if (!cameras.empty())
      spdlog::warn("{}: {} camera{} not used ({}): [camera] from_model = {{ object = \"{}\", name = ... }} takes one",
                   file, cameras.size(), cameras.size() == 1 ? "" : "s", listed(cameras), scene.desc.objects[i].name);
    if (!lights.empty())
      spdlog::warn("{}: {} light{} not used ({}): a [[light]] with from_model = {{ object = \"{}\" }} takes them", file,
                   lights.size(), lights.size() == 1 ? "" : "s", listed(lights), scene.desc.objects[i].name);
  }
}

}  // namespace

Scene build_scene(SceneDesc desc) {
  Scene scene;
  std::map<std::string, std::shared_ptr<const Model>> by_file;
  for (size_t i = 0; i < desc.objects.size(); ++i) {
    const ObjectDesc& o = desc.objects[i];
    SceneObject object;
    object.name = o.name;
    if (o.shape == BuiltinShape::none) {
      auto& cached = by_file[o.resolved_file];
      if (!cached) cached = shared_model_file(desc, i);
      object.model = cached;
    } else {
      object.model = load_object_model(desc, i);
    }
    check_reach(desc, i, *object.model);
    object.track = object_track(o);
    if (o.nir_reflectivity) object.nir_reflectivity = static_cast<float>(*o.nir_reflectivity);
    scene.objects.push_back(std::move(object));
  }
  scene.desc = std::move(desc);
  std::set<const void*> taken;  // the models' cameras and lights that from_model took
  if (scene.desc.camera.from_model) place_camera_from_model(scene, taken);
  place_lights_from_models(scene, taken);
  note_cameras_and_lights_not_taken(scene, taken);
  return scene;
}

}  // namespace tof
