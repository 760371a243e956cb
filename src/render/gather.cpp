#include <tbb/blocked_range2d.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "tof/render/renderer.h"

namespace tof {

void gather_image(const Renderer& renderer, const View& view,
                  const std::function<void(const Tile&, const SampleBuffer&)>& consume, int tile_px) {
  const Intrinsics& k = view.lens->intrinsics();
  if (tile_px <= 0) tile_px = std::clamp(int(std::lround(16.0 / std::sqrt(double(view.pattern->count())))), 4, 16);
  const int tiles_x = (k.width + tile_px - 1) / tile_px, tiles_y = (k.height + tile_px - 1) / tile_px;
  tbb::enumerable_thread_specific<SampleBuffer> buffers;
  tbb::parallel_for(tbb::blocked_range2d<int>(0, tiles_y, 1, 0, tiles_x, 1), [&](const tbb::blocked_range2d<int>& r) {
    SampleBuffer& buffer = buffers.local();
    for (int ty = r.rows().begin(); ty != r.rows().end(); ++ty)
      for (int tx = r.cols().begin(); tx != r.cols().end(); ++tx) {
        Tile tile{tx * tile_px, ty * tile_px, std::min(k.width, (tx + 1) * tile_px),
                  std::min(k.height, (ty + 1) * tile_px)};
        renderer.gather(view, tile, buffer);
        consume(tile, buffer);
      }
  });
}

float LightPlacement::emission(const Eigen::Vector3f& towards) const {
  const Eigen::Vector3f axis = axis_world.normalized().cast<float>();
  if (profile)
    return (*profile)(x_world.cast<float>().dot(towards), y_world.cast<float>().dot(towards), axis.dot(towards));
  return cone_cos < -1.0 || axis.dot(towards) >= float(cone_cos) ? 1.0f : 0.0f;
}

std::vector<LightPlacement> place_lights(const std::vector<LightDesc>& lights, const std::vector<Pose>& poses,
                                         const Pose& camera_to_world) {
  std::vector<LightPlacement> out;
  for (size_t i = 0; i < lights.size(); ++i) {
    const LightDesc& light = lights[i];
    const Eigen::Vector3d& position = poses[i].position;
    LightPlacement p;
    // A world light's frame of reference is the world's (or the model's that carries it); a
    // rig light's turns with the camera (by the quaternion itself, as the camera's rays do).
    const Eigen::Quaterniond frame = light.world() ? poses[i].orientation : camera_to_world.orientation;
    p.at_optical_centre = !light.world() && position.squaredNorm() == 0.0;
    p.position_world = light.world() ? position : Eigen::Vector3d(camera_to_world.position + frame * position);
    const Eigen::Vector3d direction =
        light.direction ? Eigen::Vector3d((*light.direction)[0], (*light.direction)[1], (*light.direction)[2])
                        : Eigen::Vector3d(0, 0, -1);
    p.axis_world = frame * direction;
    if (light.cone_deg && *light.cone_deg > 0) p.cone_cos = std::cos(*light.cone_deg * M_PI / 360.0);
    if (light.profile) {
      p.profile = light.profile;
      // The profile's y: `up` (else the frame's +y, or +x when the axis is along y) made
      // perpendicular to the axis; x = axis x y: for a rig light along the optical axis with
      // the default up, phi = 0 points to the image's right and phi = 90 degrees up.
      Eigen::Vector3d up =
          light.up ? Eigen::Vector3d((*light.up)[0], (*light.up)[1], (*light.up)[2]) : Eigen::Vector3d(0, 1, 0);
      up = frame * up;
      const Eigen::Vector3d axis = p.axis_world.normalized();
      Eigen::Vector3d y = up - up.dot(axis) * axis;
      if (y.norm() < 1e-9) {
        const Eigen::Vector3d other = frame * Eigen::Vector3d(1, 0, 0);
        y = other - other.dot(axis) * axis;
      }
      p.y_world = y.normalized();
      p.x_world = axis.cross(p.y_world);
    }
    out.push_back(p);
  }
  return out;
}

}  // namespace tof
