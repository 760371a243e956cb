#pragma once
// A rigid pose with scale, and how keyframes between poses are interpolated: what the
// animation tracks work with (the scene's descriptions are turned into them in scene/).
#include <Eigen/Geometry>

namespace tof {

enum class Interpolation { linear, catmull_rom };
enum class RotationInterpolation { slerp, squad };

struct Pose {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d scale = Eigen::Vector3d::Ones();

  // object -> world: scale first, then rotate, then translate.
  Eigen::Affine3d matrix() const {
    Eigen::Affine3d m = Eigen::Affine3d::Identity();
    m.translate(position);
    m.rotate(orientation);
    m.scale(scale);
    return m;
  }
};

}  // namespace tof
