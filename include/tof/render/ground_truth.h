#pragma once
// The ground-truth channels of docs/output.md from each pixel's centre ray.
#include "tof/core/frame.h"
#include "tof/render/renderer.h"

namespace tof {

// gt_distance, gt_depth, gt_normal (OpenCV camera frame), object_id, reflectivity. The view's
// pattern is replaced by the pixel centre and its lens by the lens centre (no depth of
// field); distortion is kept, so each pixel's ray is the real lens's chief ray.
Frame render_ground_truth(const Renderer& renderer, const View& view);

}  // namespace tof
