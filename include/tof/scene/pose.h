#pragma once
// Poses from the scene file's descriptions (Pose itself is in anim/pose.h).
#include <Eigen/Geometry>

#include "tof/anim/pose.h"
#include "tof/scene/scene_desc.h"

namespace tof {

Eigen::Quaterniond to_quaternion(const AxisAngle& aa);

// The rotation of the camera rig frame (x right, y up, looking down -z) that looks from
// `position` towards `look_at` with `up` as near to the image's up as possible.
Eigen::Quaterniond look_at_rotation(const Vec3d& position, const Vec3d& look_at, const Vec3d& up);

Pose object_pose(const ObjectDesc& object);
// Rig -> world, without scale.
Pose camera_pose(const CameraDesc& camera);

inline Eigen::Vector3d to_eigen(const Vec3d& v) { return {v[0], v[1], v[2]}; }

}  // namespace tof
