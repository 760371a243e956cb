#include "tof/anim/track.h"

#include <algorithm>
#include <cmath>

namespace tof {
namespace {

// Unit-quaternion logarithm and exponential (pure quaternions as 3-vectors).
Eigen::Vector3d log_unit(const Eigen::Quaterniond& q) {
  const double v = q.vec().norm();
  if (v < 1e-15) return Eigen::Vector3d::Zero();
  return q.vec() / v * std::atan2(v, q.w());
}

Eigen::Quaterniond exp_pure(const Eigen::Vector3d& a) {
  const double angle = a.norm();
  if (angle < 1e-15) return Eigen::Quaterniond::Identity();
  const Eigen::Vector3d v = a / angle * std::sin(angle);
  return Eigen::Quaterniond(std::cos(angle), v.x(), v.y(), v.z());
}

// Consecutive keys on the same hemisphere, so that slerp takes the short way round.
std::vector<Eigen::Quaterniond> aligned(std::vector<Eigen::Quaterniond> q) {
  for (size_t i = 1; i < q.size(); ++i)
    if (q[i - 1].dot(q[i]) < 0) q[i].coeffs() = -q[i].coeffs();
  return q;
}

}  // namespace

Eigen::Vector3d catmull_rom(const std::vector<double>& t, const std::vector<Eigen::Vector3d>& p, size_t k, double s) {
  const size_t last = p.size() - 1;
  const size_t prev = k == 0 ? 0 : k - 1, next = std::min(k + 2, last);
  const double dt = t[k + 1] - t[k];
  const Eigen::Vector3d m0 = (p[k + 1] - p[prev]) / (t[k + 1] - t[prev]);
  const Eigen::Vector3d m1 = (p[next] - p[k]) / (t[next] - t[k]);
  const double s2 = s * s, s3 = s2 * s;
  return (2 * s3 - 3 * s2 + 1) * p[k] + (s3 - 2 * s2 + s) * dt * m0 + (-2 * s3 + 3 * s2) * p[k + 1] +
         (s3 - s2) * dt * m1;
}

std::vector<Eigen::Quaterniond> squad_controls(const std::vector<Eigen::Quaterniond>& q) {
  std::vector<Eigen::Quaterniond> s(q.size());
  const size_t n = q.size();
  for (size_t i = 0; i < n; ++i) {
    // Past the ends, the neighbour is mirrored (q0 (q1^-1 q0)), so that the curve leaves the
    // first key and reaches the last at the speed of its neighbouring segment, as the
    // duplicated end keys do for Catmull-Rom positions.
    const Eigen::Quaterniond prev = i > 0 ? q[i - 1] : (n > 1 ? q[0] * (q[1].conjugate() * q[0]) : q[0]);
    const Eigen::Quaterniond next =
        i + 1 < n ? q[i + 1] : (n > 1 ? q[n - 1] * (q[n - 2].conjugate() * q[n - 1]) : q[0]);
    const Eigen::Quaterniond inv = q[i].conjugate();
    const Eigen::Vector3d a = -(log_unit(inv * next) + log_unit(inv * prev)) / 4.0;
    s[i] = (q[i] * exp_pure(a)).normalized();
  }
  return s;
}

Eigen::Quaterniond squad(const std::vector<Eigen::Quaterniond>& q, const std::vector<Eigen::Quaterniond>& c, size_t k,
                         double s) {
  // slerp without the shortest-path flip: squad's inner pair must not be turned around.
  auto raw_slerp = [](const Eigen::Quaterniond& a, const Eigen::Quaterniond& b, double h) {
    const double d = std::clamp(a.dot(b), -1.0, 1.0);
    const double angle = std::acos(d);
    if (angle < 1e-12) return a;
    Eigen::Quaterniond out;
    out.coeffs() = (std::sin((1 - h) * angle) * a.coeffs() + std::sin(h * angle) * b.coeffs()) / std::sin(angle);
    return out;
  };
  return raw_slerp(raw_slerp(q[k], q[k + 1], s), raw_slerp(c[k], c[k + 1], s), 2 * s * (1 - s)).normalized();
}

PoseTrack::PoseTrack(Pose static_pose) : static_pose_(static_pose) {}

PoseTrack::PoseTrack(std::vector<PoseKeyframe> keys, Interpolation positions, RotationInterpolation rotations,
                     bool loop)
    : keys_(std::move(keys)), positions_(positions), rotations_(rotations), loop_(loop) {
  if (!keys_.empty()) static_pose_ = keys_.front().pose;
  std::vector<Eigen::Quaterniond> q;
  for (const auto& k : keys_) q.push_back(k.pose.orientation.normalized());
  q = aligned(q);
  for (size_t i = 0; i < keys_.size(); ++i) keys_[i].pose.orientation = q[i];
  if (rotations_ == RotationInterpolation::squad) squad_controls_ = squad_controls(q);
}

double PoseTrack::local_time(double t) const {
  const double first = keys_.front().time_s, last = keys_.back().time_s;
  if (loop_ && last > first) {
    double u = std::fmod(t - first, last - first);
    if (u < 0) u += last - first;
    return first + u;
  }
  return std::clamp(t, first, last);
}

Pose PoseTrack::at(double time_s) const {
  if (keys_.size() <= 1) return keys_.empty() ? static_pose_ : keys_.front().pose;
  const double t = local_time(time_s);
  // The segment [t_k, t_k+1] holding t.
  size_t k = 0;
  while (k + 2 < keys_.size() && t >= keys_[k + 1].time_s) ++k;
  const double s = (t - keys_[k].time_s) / (keys_[k + 1].time_s - keys_[k].time_s);
  const Pose &a = keys_[k].pose, &b = keys_[k + 1].pose;
  Pose out;
  if (positions_ == Interpolation::linear) {
    out.position = (1 - s) * a.position + s * b.position;
    out.scale = (1 - s) * a.scale + s * b.scale;
  } else {
    std::vector<double> times;
    std::vector<Eigen::Vector3d> p, sc;
    for (const auto& key : keys_) {
      times.push_back(key.time_s);
      p.push_back(key.pose.position);
      sc.push_back(key.pose.scale);
    }
    out.position = catmull_rom(times, p, k, s);
    out.scale = catmull_rom(times, sc, k, s);
  }
  if (rotations_ == RotationInterpolation::squad) {
    std::vector<Eigen::Quaterniond> q;
    for (const auto& key : keys_) q.push_back(key.pose.orientation);
    out.orientation = squad(q, squad_controls_, k, s);
  } else {
    out.orientation = a.orientation.slerp(s, b.orientation);
  }
  return out;
}

}  // namespace tof
