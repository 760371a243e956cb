#pragma once
// The Embree ray caster. Configure, then commit: the constructor builds one BVH per distinct
// mesh and a top-level scene made of instances only (one per object), after which the
// renderer is immutable and may be used from any number of threads.
#include <memory>

#include "tof/core/frame.h"
#include "tof/render/camera.h"
#include "tof/scene/scene.h"

namespace tof {

class EmbreeRenderer {
 public:
  explicit EmbreeRenderer(const Scene& scene);
  ~EmbreeRenderer();
  EmbreeRenderer(const EmbreeRenderer&) = delete;
  EmbreeRenderer& operator=(const EmbreeRenderer&) = delete;

  // The ground-truth channels of CONTRACT.md section 4 from pixel-centre rays:
  // gt_distance, gt_depth, gt_normal, object_id, reflectivity.
  Frame render_ground_truth(const Intrinsics& intrinsics, const Pose& camera_to_world) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tof
