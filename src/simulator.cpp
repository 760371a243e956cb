#include "tof/simulator.h"

#include <fmt/format.h>

#include "tof/core/error.h"
#include "tof/render/embree_renderer.h"

namespace tof {

Simulator::Simulator(SceneDesc desc)
    : scene_(build_scene(std::move(desc))),
      intrinsics_(Intrinsics::from_sensor(scene_.desc.sensor)),
      renderer_(std::make_unique<EmbreeRenderer>(scene_)) {}

Simulator::~Simulator() = default;

FrameTiming Simulator::timing(int frame_index) const {
  return frame_timing(scene_.desc.sensor, scene_.desc.sequence, frame_index);
}

Frame Simulator::render(int frame_index) const {
  if (frame_index < 0 || frame_index >= frame_count())
    throw InputError(fmt::format("frame {} is outside the sequence (0 .. {})", frame_index, frame_count() - 1));
  Frame frame = renderer_->render_ground_truth(intrinsics_, camera_pose(scene_.desc.camera));
  frame.index = frame_index;
  return frame;
}

std::vector<std::string> Simulator::pending_features() const {
  const SceneDesc& d = scene_.desc;
  std::vector<std::string> out;
  bool keys = !d.camera.keys.empty();
  for (const auto& o : d.objects) keys |= !o.keys.empty();
  if (keys) out.push_back("keyframe animation: poses are held at their static values");
  if (!d.pipeline.empty()) out.push_back("[[pipeline]] stages: parsed and kept, not yet run");
  if (d.sampling.spatial > 1 || d.sampling.temporal > 1)
    out.push_back("super-sampling: ground truth uses the pixel-centre ray only");
  bool distorted = false;
  for (double k : d.sensor.distortion) distorted |= k != 0.0;
  if (distorted) out.push_back("lens distortion: rays are pinhole rays");
  if (d.sensor.depth_of_field) out.push_back("depth of field: rays are pinhole rays");
  return out;
}

}  // namespace tof
