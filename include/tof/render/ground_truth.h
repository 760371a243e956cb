#pragma once
// The ground-truth channels of docs/output.md from each pixel's centre ray.
#include <Eigen/Core>

#include "tof/core/frame.h"
#include "tof/render/renderer.h"

namespace tof {

// gt_distance, gt_depth, gt_normal (OpenCV camera frame), object_id, part_id, reflectivity,
// added to a frame and filled from samples of pixel-centre rays, tile by tile (tiles of one
// image may be filled concurrently).
class GroundTruthImage {
 public:
  // What a SampleBuffer must hold to fill them.
  static SampleFields fields();
  // Adds the channels to `frame` for a view of `lens`'s image with `camera_to_world`.
  GroundTruthImage(Frame& frame, const Lens& lens, const Pose& camera_to_world);
  // One tile's samples, one per pixel, each the pixel's centre ray through the lens centre.
  void fill(const SampleBuffer& samples);

 private:
  float *distance_, *depth_, *normal_, *reflectivity_;
  int32_t *object_id_, *part_id_;
  Eigen::Matrix3d world_to_rig_;
};

// The view's pattern is replaced by the pixel centre and its lens by the lens centre (no depth
// of field); distortion is kept, so each pixel's ray is the real lens's chief ray.
Frame render_ground_truth(const Renderer& renderer, const View& view);

}  // namespace tof
