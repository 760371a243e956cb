#pragma once
// The gathering stage's output for one tile: every sample of every pixel, as structure of
// arrays (the paper's "gathering fragment program" output, per ray instead of per fragment).
// Positions and normals are in the world frame; normals face the camera.
#include <cstdint>
#include <vector>

#include "tof/scene/mesh.h"

namespace tof {

struct SampleBuffer {
  int count = 0;   // samples in use
  int lights = 0;  // illuminators per sample

  std::vector<int32_t> pixel;      // image pixel index v * W + u
  std::vector<uint16_t> sample;    // index into the SamplePattern
  std::vector<float> weight;       // the pattern's weight of this sample (sums to 1 per pixel)
  std::vector<uint8_t> hit;        // 1 when the ray hit a surface; the rest is then valid
  std::vector<float> distance_m;   // radial distance from the optical centre (thin lens: the
                                   // equal-optical-path distance, see docs/physics.md)
  std::vector<float> depth_m;      // z of the hit in the OpenCV camera frame
  std::vector<float> cos_axis;     // cosine between the pixel's chief ray and the optical axis
  std::vector<Vec3f> position;     // hit point
  std::vector<Vec3f> normal;       // shading normal
  std::vector<Vec3f> geometric_normal;
  std::vector<int32_t> object_id;  // -1 for no hit
  std::vector<uint32_t> material_id;  // index into the object's mesh materials
  std::vector<float> reflectivity;    // NIR reflectivity at the hit
  // Per sample and illuminator, at [sample * lights + light]:
  std::vector<float> light_distance_m;  // |L - P|
  std::vector<float> light_cos;         // cosine between the normal and the direction to L, >= 0
  std::vector<uint8_t> light_visible;   // 1 when nothing blocks P from L

  void resize(int samples, int light_count) {
    count = samples;
    lights = light_count;
    const size_t n = size_t(samples), nl = n * size_t(light_count);
    pixel.resize(n), sample.resize(n), weight.resize(n), hit.resize(n), distance_m.resize(n), depth_m.resize(n);
    cos_axis.resize(n), position.resize(n), normal.resize(n), geometric_normal.resize(n), object_id.resize(n);
    material_id.resize(n), reflectivity.resize(n);
    light_distance_m.resize(nl), light_cos.resize(nl), light_visible.resize(nl);
  }
};

}  // namespace tof
