#pragma once
// A mesh's bottom-level Embree scene (its BVH), shared by every renderer that traces the same
// mesh while any of them lives. A BVH depends on the triangles alone, so the viewer's edits
// (a pose, a reflectivity, a sensor or stage key: each builds a new Simulator over the same
// loaded models) reuse it instead of building it again.
#include <embree3/rtcore.h>

#include <memory>

#include "tof/import/mesh.h"

namespace tof {

class MeshBvh {
 public:
  // Builds the BVH of `mesh`. Throws RuntimeError when Embree fails (out of memory).
  explicit MeshBvh(const Mesh& mesh);
  ~MeshBvh();
  MeshBvh(const MeshBvh&) = delete;
  MeshBvh& operator=(const MeshBvh&) = delete;
  RTCScene scene() const { return scene_; }

 private:
  RTCScene scene_ = nullptr;
};

// The BVH of `mesh`, built on first use and shared while anything holds it. `owner` keeps the
// mesh alive as long as its BVH is (so the mesh's address keeps naming it).
std::shared_ptr<const MeshBvh> shared_mesh_bvh(const Mesh& mesh, std::shared_ptr<const void> owner);

// How many mesh BVHs this process has built (an observable for tests of the sharing).
size_t mesh_bvh_builds();

// Turns Embree's device error, if any, into a RuntimeError about building `what`.
void throw_if_embree_failed(RTCDevice device, const char* what);

}  // namespace tof
