#pragma once
// Keyframe tracks (the paper's keyframe animation, III-B): positions linear or Catmull-Rom,
// orientations as unit quaternions by slerp or squad, scales like positions. Before the first
// key and after the last the pose is held, unless the track loops.
#include <vector>

#include <Eigen/Geometry>

#include "tof/anim/pose.h"

namespace tof {

struct PoseKeyframe {
  double time_s = 0;
  Pose pose;  // complete: what the file's key left out is filled from the static pose
};

class PoseTrack {
 public:
  // A track without keys is the static pose at every time.
  explicit PoseTrack(Pose static_pose = {});
  PoseTrack(std::vector<PoseKeyframe> keys, Interpolation positions, RotationInterpolation rotations, bool loop);

  Pose at(double time_s) const;
  bool animated() const { return keys_.size() > 1; }

 private:
  // Maps `time_s` into the key range: held at the ends, or wrapped when looping.
  double local_time(double time_s) const;

  Pose static_pose_;
  std::vector<PoseKeyframe> keys_;
  Interpolation positions_ = Interpolation::linear;
  RotationInterpolation rotations_ = RotationInterpolation::slerp;
  bool loop_ = false;
  std::vector<Eigen::Quaterniond> squad_controls_;  // one per key, for squad
};

// Catmull-Rom as a time-parameterised cardinal spline: tangents
// (P[k+1] - P[k-1]) / (t[k+1] - t[k-1]) with the end keys duplicated, so the curve passes
// through every key at its time. `k` is the segment [t_k, t_k+1], s in [0, 1].
Eigen::Vector3d catmull_rom(const std::vector<double>& times, const std::vector<Eigen::Vector3d>& points, size_t k,
                            double s);

// Shoemake's squad between q[k] and q[k+1] with the control quaternions `controls`.
Eigen::Quaterniond squad(const std::vector<Eigen::Quaterniond>& q, const std::vector<Eigen::Quaterniond>& controls,
                         size_t k, double s);
std::vector<Eigen::Quaterniond> squad_controls(const std::vector<Eigen::Quaterniond>& q);

}  // namespace tof
