#include "tof/render/camera.h"

#include <cmath>

namespace tof {

Intrinsics Intrinsics::from_sensor(const SensorDesc& sensor) {
  Intrinsics k;
  k.width = sensor.width;
  k.height = sensor.height;
  if (sensor.fx) {
    k.fx = *sensor.fx;
    k.fy = *sensor.fy;
  } else if (sensor.fx_from_focal_length) {
    k.fx = k.fy = sensor.focal_length_mm * 1e-3 / (sensor.pixel_pitch_um * 1e-6);
  } else {
    // The image spans W pixels edge to edge (-0.5 .. W-0.5): that span is the field of view.
    k.fx = k.fy = sensor.width / (2.0 * std::tan(sensor.fov_deg * M_PI / 360.0));
  }
  k.cx = sensor.cx.value_or((sensor.width - 1) / 2.0);
  k.cy = sensor.cy.value_or((sensor.height - 1) / 2.0);
  k.distortion = sensor.distortion;
  k.distortion_model = sensor.distortion_model;
  return k;
}

std::vector<std::string> Intrinsics::distortion_names() const {
  if (distortion_model == DistortionModel::fisheye) return {"k1", "k2", "k3", "k4"};
  std::vector<std::string> names{"k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6"};
  names.resize(distortion.size());
  return names;
}

Eigen::Matrix4d opencv_camera_to_world(const Pose& rig_to_world) {
  // OpenCV camera frame -> rig (flip y and z) -> world.
  Eigen::Matrix3d rotation = rig_to_world.orientation.toRotationMatrix();
  rotation.col(1) *= -1.0;
  rotation.col(2) *= -1.0;
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = rotation;
  m.topRightCorner<3, 1>() = rig_to_world.position;
  return m;
}

}  // namespace tof
