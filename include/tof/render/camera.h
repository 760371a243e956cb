#pragma once
// The camera's intrinsics (OpenCV convention: pixel centres at integer coordinates, x right,
// y down, z forward) and its pose.
#include <array>

#include <Eigen/Geometry>

#include "tof/scene/pose.h"
#include "tof/scene/scene_desc.h"

namespace tof {

struct Intrinsics {
  int width = 0;
  int height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  std::array<double, 5> distortion{0, 0, 0, 0, 0};  // k1, k2, p1, p2, k3

  // From fov_deg (horizontal, fx = fy) or explicit fx/fy; principal point ((W-1)/2, (H-1)/2)
  // unless given.
  static Intrinsics from_sensor(const SensorDesc& sensor);
};

// OpenCV camera frame (x right, y down, z forward) -> rig frame (x right, y up, -z forward).
inline Eigen::Vector3d opencv_to_rig(const Eigen::Vector3d& v) { return {v.x(), -v.y(), -v.z()}; }
inline Eigen::Vector3d rig_to_opencv(const Eigen::Vector3d& v) { return {v.x(), -v.y(), -v.z()}; }

}  // namespace tof
