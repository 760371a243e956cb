#pragma once
// The loaded scene: meshes in memory, objects with poses, camera and lights. Built from a
// SceneDesc; immutable afterwards and shared by every rendering thread.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "tof/anim/track.h"
#include "tof/import/mesh.h"
#include "tof/import/model_loader.h"
#include "tof/scene/pose.h"
#include "tof/scene/scene_desc.h"

namespace tof {

struct SceneObject {
  std::string name;
  std::shared_ptr<const Model> model;     // shared between objects that use the same file
  PoseTrack track;                        // object -> world over time
  std::optional<float> nir_reflectivity;  // overrides the mesh's per-triangle values
};

// A camera or light a model file carries: its object's pose over time times its place in
// the file (which the file's animation may move).
struct AnchoredPose {
  size_t object = 0;
  ModelAnchor anchor;
};

struct Scene {
  SceneDesc desc;
  std::vector<SceneObject> objects;                        // in file order; object_id is the index
  std::optional<AnchoredPose> camera_anchor;               // [camera] from_model
  std::vector<std::optional<AnchoredPose>> light_anchors;  // per desc.lights: [[light]] from_model

  size_t triangle_count() const;
  // The world pose (unit scale) of an anchored camera or light at a time.
  Pose pose_of(const AnchoredPose& anchored, double time_s) const;
};

// Builds the model of one object description (built-in shape or model file). Errors point at
// the object's `file` key in the scene.
std::shared_ptr<const Model> load_object_model(const SceneDesc& desc, size_t object_index);

// Loads every model (each file once) and places the objects. Throws InputError.
Scene build_scene(SceneDesc desc);

}  // namespace tof
