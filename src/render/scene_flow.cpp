#include "tof/render/scene_flow.h"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "tof/render/camera.h"

namespace tof {
namespace {

// World -> OpenCV camera frame of a rig pose.
struct CameraFrame {
  Eigen::Matrix3d world_to_camera;
  Eigen::Vector3d centre;
  explicit CameraFrame(const Pose& camera_to_world) : centre(camera_to_world.position) {
    world_to_camera = opencv_camera_to_world(camera_to_world).topLeftCorner<3, 3>().transpose();
  }
  Eigen::Vector3d operator()(const Eigen::Vector3d& world) const { return world_to_camera * (world - centre); }
};

}  // namespace

void add_flow(const Renderer& renderer, const View& now, const View& later, Frame& frame, FlowChannels channels) {
  if (!channels.optical && !channels.scene) return;
  if (!now.scene || !later.scene || now.scene->instance_to_world.size() != later.scene->instance_to_world.size())
    throw std::logic_error("add_flow: views of different scenes");
  const Intrinsics& k = now.lens->intrinsics();
  const int width = k.width, height = k.height;
  constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
  float* flow = channels.optical ? frame.add(channel::flow, width, height) : nullptr;
  float* scene_flow = channels.scene ? frame.add(channel::scene_flow, width, height) : nullptr;

  const SamplePattern centre = SamplePattern::centre();
  View rays = now;
  rays.pattern = &centre;
  rays.fields = SampleFields::none().add(SampleField::position).add(SampleField::instance);
  rays.bounces = 0;
  rays.lights.clear();
  const CameraFrame camera_now(now.camera_to_world), camera_later(later.camera_to_world);
  const std::vector<Eigen::Affine3d>& pose_now = now.scene->instance_to_world;
  const std::vector<Eigen::Affine3d>& pose_later = later.scene->instance_to_world;

  gather_image(renderer, rays, [&](const Tile&, const SampleBuffer& b) {
    for (int i = 0; i < b.count; ++i) {
      const size_t p = size_t(b.pixel[i]);
      if (!b.hit[i] || b.instance[i] < 0) {
        if (flow) flow[2 * p] = flow[2 * p + 1] = kNaN;
        if (scene_flow) scene_flow[3 * p] = scene_flow[3 * p + 1] = scene_flow[3 * p + 2] = kNaN;
        continue;
      }
      const size_t piece = size_t(b.instance[i]);
      const Eigen::Vector3d world(b.position[i].x, b.position[i].y, b.position[i].z);
      // The same material point at the later time: through the piece's own frame.
      const Eigen::Vector3d world_later = pose_later[piece] * (pose_now[piece].inverse() * world);
      const Eigen::Vector3d seen_now = camera_now(world), seen_later = camera_later(world_later);
      if (scene_flow)
        for (int c = 0; c < 3; ++c) scene_flow[3 * p + size_t(c)] = float(seen_later[c] - seen_now[c]);
      if (!flow) continue;
      if (!(seen_later.z() > 0)) {
        flow[2 * p] = flow[2 * p + 1] = kNaN;
        continue;
      }
      const Eigen::Vector2d image = distort(k, seen_later.head<2>() / seen_later.z());
      const double u = double(p % size_t(width)), v = double(p / size_t(width));
      const double du = k.fx * image.x() + k.cx - u, dv = k.fy * image.y() + k.cy - v;
      // A point barely in front of the image plane projects beyond any image (and any float).
      const bool representable = std::abs(du) < 1e9 && std::abs(dv) < 1e9;
      flow[2 * p] = representable ? float(du) : kNaN;
      flow[2 * p + 1] = representable ? float(dv) : kNaN;
    }
  });
}

}  // namespace tof
