#include "tof/scene/pose.h"

#include <cmath>

namespace tof {

Eigen::Quaterniond to_quaternion(const AxisAngle& aa) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(aa.angle_deg * M_PI / 180.0, to_eigen(aa.axis).normalized()));
}

Eigen::Quaterniond look_at_rotation(const Vec3d& position, const Vec3d& look_at, const Vec3d& up) {
  Eigen::Vector3d forward = (to_eigen(look_at) - to_eigen(position)).normalized();
  Eigen::Vector3d right = forward.cross(to_eigen(up)).normalized();
  Eigen::Vector3d true_up = right.cross(forward);
  Eigen::Matrix3d r;
  r.col(0) = right;
  r.col(1) = true_up;
  r.col(2) = -forward;
  return Eigen::Quaterniond(r).normalized();
}

Pose object_pose(const ObjectDesc& object) {
  Pose p;
  p.position = to_eigen(object.position);
  p.orientation = to_quaternion(object.orientation);
  p.scale = to_eigen(object.scale);
  return p;
}

Pose camera_pose(const CameraDesc& camera) {
  Pose p;
  p.position = to_eigen(camera.position);
  p.orientation = camera.orientation ? to_quaternion(*camera.orientation)
                                     : look_at_rotation(camera.position, camera.look_at, camera.up);
  return p;
}

}  // namespace tof
