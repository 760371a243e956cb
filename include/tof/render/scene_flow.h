#pragma once
// Optical and scene flow ground truth (docs/output.md): the surface point each pixel-centre ray
// hits at one time, carried with the rigid piece it lies on (an object, or an animated part of
// its model) to another time, and seen by the camera at that time.
#include "tof/core/frame.h"
#include "tof/render/renderer.h"

namespace tof {

// Which of the two channels to add.
struct FlowChannels {
  bool optical = false;  // "flow": float32 (H, W, 2), pixels
  bool scene = false;    // "scene_flow": float32 (H, W, 3), metres
};

// Adds `flow` and/or `scene_flow` to `frame` for the pixel-centre rays of `now` (its pose,
// scene and lens; the lens centre, so no depth of field): flow is where the hit point projects
// in `later`'s camera (with the lens's distortion) minus the pixel centre, (du, dv) with u
// right and v down; scene_flow is the point's position in `later`'s OpenCV camera frame minus
// its position in `now`'s. NaN where the ray hits nothing, and flow NaN where the point is on
// or behind `later`'s image plane (z <= 0, or so close to it that it projects beyond 1e9 px).
// `now` and `later` must be poses of one renderer.
void add_flow(const Renderer& renderer, const View& now, const View& later, Frame& frame, FlowChannels channels);

}  // namespace tof
