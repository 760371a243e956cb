#include "tof/render/camera_rays.h"

#include "tof/render/renderer.h"

namespace tof {

void tile_samples(const Lens& lens, const SamplePattern& pattern, const Tile& tile, size_t padded, int32_t* pixel,
                  uint16_t* sample, float* weight, TileSamples& out) {
  const int per_pixel = pattern.count();
  const Intrinsics& intrinsics = lens.intrinsics();
  const int width = intrinsics.width;
  const bool thin = lens.thin_lens(), distorted = lens.distorted();
  const double inv_fx = 1.0 / intrinsics.fx, inv_fy = 1.0 / intrinsics.fy;
  // Without distortion x depends on the column and y on the row only: tabulate those first.
  thread_local std::vector<float> column_x, row_y;
  const int tile_w = tile.x1 - tile.x0, tile_h = tile.y1 - tile.y0;
  out.x.resize(padded);
  out.y.resize(padded);
  out.off_centre.resize(size_t(per_pixel));
  column_x.resize(size_t(tile_w) * per_pixel);
  row_y.resize(size_t(tile_h) * per_pixel);
  thread_local std::vector<float> weights;
  weights.resize(size_t(per_pixel));
  for (int s = 0; s < per_pixel; ++s) {
    const PixelSample& ps = pattern[s];
    out.off_centre[size_t(s)] = thin && (ps.lens.x() != 0 || ps.lens.y() != 0);
    weights[size_t(s)] = float(ps.weight);
    for (int u = 0; u < tile_w; ++u)
      column_x[size_t(u) * per_pixel + s] = float((tile.x0 + u + ps.du - intrinsics.cx) * inv_fx);
    for (int v = 0; v < tile_h; ++v)
      row_y[size_t(v) * per_pixel + s] = float((tile.y0 + v + ps.dv - intrinsics.cy) * inv_fy);
  }
  if (distorted)
    out.area_scale.resize(padded);
  else
    out.area_scale.clear();
  float* __restrict x = out.x.data();
  float* __restrict y = out.y.data();
  // A row of the tile is tile_w x per_pixel consecutive samples; without distortion its x are
  // column_x as they lie and its y the row's per_pixel values over and over.
  const size_t row_samples = size_t(tile_w) * per_pixel;
  size_t i = 0;
  for (int v = tile.y0; v < tile.y1; ++v, i += row_samples) {
    int32_t* __restrict row_pixel = pixel + i;
    uint16_t* __restrict row_sample = sample + i;
    float* __restrict row_weight = weight + i;
    const int32_t first_pixel = v * width + tile.x0;
    if (per_pixel == 1) {
      const float w = weights[0], row = row_y[size_t(v - tile.y0)];
      for (size_t j = 0; j < row_samples; ++j)
        row_pixel[j] = first_pixel + int32_t(j), row_sample[j] = 0, row_weight[j] = w, y[i + j] = row;
    } else {
      for (size_t j = 0; j < row_samples; ++j) {
        const size_t s = j % size_t(per_pixel);
        row_pixel[j] = first_pixel + int32_t(j / size_t(per_pixel));
        row_sample[j] = uint16_t(s);
        row_weight[j] = weights[s];
        y[i + j] = row_y[size_t(v - tile.y0) * per_pixel + s];
      }
    }
    if (!distorted) {
      std::copy(column_x.begin(), column_x.begin() + ptrdiff_t(row_samples), x + i);
      continue;
    }
    for (int u = tile.x0; u < tile.x1; ++u)
      for (int s = 0; s < per_pixel; ++s) {
        const size_t k = i + size_t(u - tile.x0) * per_pixel + size_t(s);
        const PixelSample& ps = pattern[s];
        const Eigen::Vector2d xy =
            ps.du == 0 && ps.dv == 0 ? lens.undistort_pixel(u, v) : lens.undistort(u + ps.du, v + ps.dv);
        x[k] = float(xy.x());
        y[k] = float(xy.y());
        out.area_scale[k] = float(lens.area_scale(xy.x(), xy.y()));
      }
  }
  for (; i < padded; ++i) {
    pixel[i] = 0, sample[i] = 0, weight[i] = 0.0f, x[i] = 0.0f, y[i] = 0.0f;
    if (distorted) out.area_scale[i] = 0.0f;
  }
}

ThinLensRay thin_lens_ray(const Lens& lens, float x, float y, const Eigen::Vector2d& lens_point) {
  const float aperture_r = float(lens.aperture_radius_m()), focus = float(lens.focus_distance_m());
  const Eigen::Vector3f focus_point = Eigen::Vector3f(x, y, 1.0f) * focus;
  const Eigen::Vector3f origin(float(lens_point.x()) * aperture_r, float(lens_point.y()) * aperture_r, 0.0f);
  const Eigen::Vector3f to_focus = focus_point - origin;
  return {origin, to_focus.normalized(), focus_point.norm() - to_focus.norm()};
}

}  // namespace tof
