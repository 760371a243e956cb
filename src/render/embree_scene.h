#pragma once
// EmbreeRenderer's posed scene, shared by its camera-ray gathering (embree_renderer.cpp) and
// its path tracer (path_tracer.cpp). Private to src/render.
#include <embree3/rtcore.h>

#include <optional>
#include <vector>

#include <Eigen/Core>

#include "tof/render/material.h"
#include "tof/render/renderer.h"
#include "tof/import/mesh.h"

namespace tof {

// A planar mirror's plane in the world at the posed time: the image sources of the
// illuminators are reflected across it.
struct MirrorPlane {
  Eigen::Vector3f point;   // a point on the plane
  Eigen::Vector3f normal;  // unit
  unsigned instance;       // the instance whose triangles make up (part of) the plane
};

// One instance per object, posed for one time: the top level holds instances only, so
// posing is an instance-transform update plus a top-level build over a handful of boxes.
struct EmbreePosedScene final : PosedScene {
  struct Instance {
    const Mesh* mesh;
    int32_t object_id;
    Eigen::Matrix3f normal_to_world;  // inverse transpose of the linear part
    // Set when every triangle has the same value (or the object overrides the reflectivity):
    // then no per-triangle table is read, whose entries miss the cache on big meshes.
    std::optional<float> reflectivity;
    std::optional<uint32_t> material_id;
    // How a surface reflects: the model, its keys (the albedo is the hit's reflectivity times
    // albedo_scale), and whether it is Lambertian (its direct light is the light_* fields).
    struct Surface {
      const MaterialModel* material = nullptr;
      SurfaceParams params;
      float albedo_scale = 1.0f;
      bool lambertian = true;
    };
    Surface surface;                   // the object's material
    std::vector<Surface> by_material;  // `material = "model"`: one per mesh material instead
    const Surface& surface_of(unsigned prim) const {
      if (by_material.empty()) return surface;
      return by_material[material_id ? *material_id : mesh->triangle_material[prim]];
    }
  };
  RTCScene top = nullptr;
  std::vector<Instance> instances;
  std::vector<MirrorPlane> mirror_planes;
  bool all_lambertian = true;
  ~EmbreePosedScene() override {
    if (top) rtcReleaseScene(top);
  }
};

}  // namespace tof
