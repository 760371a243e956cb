#include "tof/scene/tracks.h"

#include "tof/scene/pose.h"

namespace tof {

PoseTrack object_track(const ObjectDesc& o) {
  const Pose base = object_pose(o);
  if (o.keys.empty()) return PoseTrack(base);
  std::vector<PoseKeyframe> keys;
  for (const auto& k : o.keys) {
    PoseKeyframe f{k.time_s, base};
    if (k.position) f.pose.position = to_eigen(*k.position);
    if (k.orientation) f.pose.orientation = to_quaternion(*k.orientation);
    if (k.scale) f.pose.scale = to_eigen(*k.scale);
    keys.push_back(f);
  }
  return PoseTrack(std::move(keys), o.interpolation, o.rotation_interpolation, o.loop);
}

PoseTrack camera_track(const CameraDesc& c) {
  const Pose base = camera_pose(c);
  if (c.keys.empty()) return PoseTrack(base);
  std::vector<PoseKeyframe> keys;
  for (const auto& k : c.keys) {
    PoseKeyframe f{k.time_s, base};
    const Vec3d position = k.position.value_or(c.position);
    f.pose.position = to_eigen(position);
    if (k.orientation)
      f.pose.orientation = to_quaternion(*k.orientation);
    else if (k.look_at || !c.orientation)
      f.pose.orientation = look_at_rotation(position, k.look_at.value_or(c.look_at), k.up.value_or(c.up));
    keys.push_back(f);
  }
  return PoseTrack(std::move(keys), c.interpolation, c.rotation_interpolation, c.loop);
}

PoseTrack light_track(const LightDesc& l) {
  Pose base;
  base.position = to_eigen(l.offset);
  if (l.keys.empty()) return PoseTrack(base);
  std::vector<PoseKeyframe> keys;
  for (const auto& k : l.keys) {
    PoseKeyframe f{k.time_s, base};
    if (k.position) f.pose.position = to_eigen(*k.position);
    keys.push_back(f);
  }
  return PoseTrack(std::move(keys), l.interpolation, RotationInterpolation::slerp, l.loop);
}

}  // namespace tof
