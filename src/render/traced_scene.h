#pragma once
// What the path tracer (path_tracer.h) asks of a posed scene, whatever traces its rays: the
// posed instances with their meshes, normal matrices and surfaces, the mirrors' planes
// (TracedScene), and two ray queries (the TracedSceneType concept). EmbreePosedScene is one;
// another backend (a GPU one) derives its posed scene from TracedScene, answers the same two
// queries and instantiates the tracer as it is. Private to src/render; no Embree type here.
#include <concepts>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "tof/import/mesh.h"
#include "tof/render/surfaces.h"

namespace tof {

// A planar mirror's plane in the world at the posed time: the image sources of the
// illuminators are reflected across it.
struct MirrorPlane {
  Eigen::Vector3f point;   // a point on the plane
  Eigen::Vector3f normal;  // unit
  unsigned instance;       // the instance whose triangles make up (part of) the plane
};

// One object (or animated part of its model) at its pose.
struct PosedInstance {
  const Mesh* mesh;
  int32_t object_id;
  Eigen::Matrix3f normal_to_world;  // inverse transpose of the linear part
  // Set when every triangle has the same value (or the object overrides the reflectivity):
  // then no per-triangle table is read, whose entries miss the cache on big meshes.
  std::optional<float> reflectivity;
  std::optional<uint32_t> material_id;
  Surface surface;                   // the object's material
  std::vector<Surface> by_material;  // `material = "model"`: one per mesh material instead
  const Surface& surface_of(unsigned prim) const {
    if (by_material.empty()) return surface;
    return by_material[material_id ? *material_id : mesh->triangle_material[prim]];
  }
};

// The first surface along a ray.
struct RayHit {
  unsigned instance = 0, prim = 0;          // index into TracedScene::instances; the mesh's triangle
  float t = 0;                              // along the (unit) direction
  float u = 0, v = 0;                       // barycentrics of the triangle's second and third vertex
  Eigen::Vector3f geometric_normal_object;  // in the instance's object space, not normalised
};

struct TracedScene {
  std::vector<PosedInstance> instances;
  std::vector<MirrorPlane> mirror_planes;
  bool all_lambertian = true;
};

// A backend's posed scene as the path tracer uses it: TracedScene's data and
//   first_hit(origin, unit direction, hit): the first surface at any t > 0 into `hit`, false for none;
//   occluded(origin, unit direction, max_t): whether a surface lies along the ray before max_t.
template <class S>
concept TracedSceneType = std::derived_from<S, TracedScene> &&
    requires(const S& scene, const Eigen::Vector3f& origin, const Eigen::Vector3f& direction, RayHit& hit) {
  { scene.first_hit(origin, direction, hit) } -> std::same_as<bool>;
  { scene.occluded(origin, direction, 1.0f) } -> std::same_as<bool>;
};

}  // namespace tof
