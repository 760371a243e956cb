#pragma once
// The keyframe tracks of the scene file's objects, camera and lights.
#include "tof/anim/track.h"
#include "tof/scene/scene_desc.h"

namespace tof {

// The object's track from the scene file: keys filled from the static pose.
PoseTrack object_track(const ObjectDesc& object);
// The camera rig's track. A key's orientation comes from its own look_at / orientation, else
// from the static look_at point (the camera keeps looking at it) or static orientation.
PoseTrack camera_track(const CameraDesc& camera);
// An illuminator's offset in the rig frame over time (position only).
PoseTrack light_track(const LightDesc& light);

}  // namespace tof
