#pragma once
// The camera's intrinsics (OpenCV convention: pixel centres at integer coordinates, x right,
// y down, z forward) and its pose.
#include <array>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "tof/scene/pose.h"
#include "tof/scene/scene_desc.h"

namespace tof {

struct Intrinsics {
  int width = 0;
  int height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  // As SensorDesc: opencv with 5 (k1 k2 p1 p2 k3) or 8 (... k4 k5 k6, rational) coefficients,
  // fisheye with 4 (Kannala-Brandt k1..k4).
  DistortionModel distortion_model = DistortionModel::opencv;
  std::vector<double> distortion{0, 0, 0, 0, 0};
  // The coefficients' names in order ("k1", "k2", "p1", ...), as OpenCV lists them.
  std::vector<std::string> distortion_names() const;

  // From fov_deg (horizontal, fx = fy) or explicit fx/fy; principal point ((W-1)/2, (H-1)/2)
  // unless given.
  static Intrinsics from_sensor(const SensorDesc& sensor);
};

// OpenCV camera frame (x right, y down, z forward) -> rig frame (x right, y up, -z forward).
inline Eigen::Vector3d opencv_to_rig(const Eigen::Vector3d& v) { return {v.x(), -v.y(), -v.z()}; }
inline Eigen::Vector3d rig_to_opencv(const Eigen::Vector3d& v) { return {v.x(), -v.y(), -v.z()}; }

// A camera pose (rig frame to world) as the 4 x 4 matrix from the OpenCV camera frame to world
// coordinates: what meta.json, the EXR headers and Python give as camera_to_world.
Eigen::Matrix4d opencv_camera_to_world(const Pose& rig_to_world);

}  // namespace tof
