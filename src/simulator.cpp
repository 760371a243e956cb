#include "tof/simulator.h"

#include <fmt/format.h>

#include "tof/core/error.h"
#include "tof/render/embree_renderer.h"
#include "tof/render/ground_truth.h"

namespace tof {

Simulator::Simulator(SceneDesc desc, uint64_t seed)
    : seed_(seed),
      scene_(build_scene(std::move(desc))),
      intrinsics_(Intrinsics::from_sensor(scene_.desc.sensor)),
      lens_(intrinsics_, scene_.desc.sensor.depth_of_field, scene_.desc.sensor.aperture_mm * 1e-3,
            scene_.desc.sensor.focus_distance_m),
      pattern_(SamplePattern::from_scene(scene_.desc.sampling, scene_.desc.sensor)),
      camera_track_(camera_track(scene_.desc.camera)),
      renderer_(std::make_unique<EmbreeRenderer>(scene_)) {
  for (const LightDesc& l : scene_.desc.lights) light_tracks_.push_back(light_track(l));
}

Simulator::~Simulator() = default;

FrameTiming Simulator::timing(int frame_index) const {
  return frame_timing(scene_.desc, frame_index, seed_);
}

Frame Simulator::render(int frame_index) const {
  if (frame_index < 0 || frame_index >= frame_count())
    throw InputError(fmt::format("frame {} is outside the sequence (0 .. {})", frame_index, frame_count() - 1));
  Frame frame = render_ground_truth(*renderer_, view_at(timing(frame_index).gt_time_s));
  frame.index = frame_index;
  return frame;
}

const Renderer& Simulator::renderer() const { return *renderer_; }

void Simulator::gather_exposure(const FrameTiming& timing, int exposure,
                                const std::function<void(const Tile&, const SampleBuffer&, int)>& consume) const {
  const Exposure& e = timing.exposures.at(size_t(exposure));
  for (size_t j = 0; j < e.sample_times_s.size(); ++j) {
    const View view = view_at(e.sample_times_s[j]);
    gather_image(*renderer_, view, [&](const Tile& tile, const SampleBuffer& b) { consume(tile, b, int(j)); });
  }
}

View Simulator::view_at(double time_s) const {
  View view;
  view.lens = &lens_;
  view.pattern = &pattern_;
  view.scene = renderer_->pose(time_s);
  view.camera_to_world = camera_track_.at(time_s);
  std::vector<Eigen::Vector3d> offsets;
  for (const PoseTrack& t : light_tracks_) offsets.push_back(t.at(time_s).position);
  view.lights = place_lights(offsets, view.camera_to_world);
  view.shadows = scene_.desc.sampling.shadows;
  return view;
}

std::vector<std::string> Simulator::pending_features() const {
  const SceneDesc& d = scene_.desc;
  std::vector<std::string> out;
  if (!d.pipeline.empty()) out.push_back("[[pipeline]] stages: parsed and kept, not yet run");
  if (d.sampling.spatial > 1 || d.sampling.lens > 1 || d.sampling.temporal > 1 || d.sensor.depth_of_field ||
      !d.exposures.empty())
    out.push_back("super-sampling, depth of field and the exposure schedule: gathered, but only the sensor "
                  "simulation (pending) turns them into outputs");
  return out;
}

}  // namespace tof
