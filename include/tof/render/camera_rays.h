#pragma once
// Ray generation through the lens, for any renderer: each sample of a tile as a pixel, a
// pattern index, a weight and its undistorted point (x, y) on the z = 1 image plane of the
// OpenCV camera frame; and the thin lens's ray through an aperture point. A renderer turns
// these into world rays with the camera pose and traces them.
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "tof/render/lens.h"
#include "tof/render/pixel_samples.h"

namespace tof {

struct Tile;

struct TileSamples {
  // Per sample (pixel by pixel, row by row; each pixel's pattern samples consecutive), padded
  // with zeros to `padded` entries.
  std::vector<float> x, y;          // undistorted image-plane point, z = 1
  std::vector<uint8_t> off_centre;  // per pattern sample: a thin-lens ray away from the lens centre
  std::vector<float> area_scale;    // with distortion only (else empty): Lens::area_scale per sample
};

// Fills pixel, sample and weight (each `padded` long) and `out` for every sample of `tile`.
void tile_samples(const Lens& lens, const SamplePattern& pattern, const Tile& tile, size_t padded, int32_t* pixel,
                  uint16_t* sample, float* weight, TileSamples& out);

// The thin lens's ray through the aperture point `lens_point` (unit disc) towards where the
// chief ray through (x, y, 1) meets the plane of focus, in the OpenCV camera frame.
struct ThinLensRay {
  Eigen::Vector3f origin;     // on the aperture
  Eigen::Vector3f direction;  // unit
  float path_offset_m;        // chief-ray length to the focus point minus this ray's: the
                              // equal-optical-path correction of the measured distance
};
ThinLensRay thin_lens_ray(const Lens& lens, float x, float y, const Eigen::Vector2d& lens_point);

}  // namespace tof
