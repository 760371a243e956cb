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
  out.x.assign(padded, 0.0f);
  out.y.assign(padded, 0.0f);
  out.off_centre.resize(size_t(per_pixel));
  column_x.resize(size_t(tile_w) * per_pixel);
  row_y.resize(size_t(tile_h) * per_pixel);
  for (int s = 0; s < per_pixel; ++s) {
    const PixelSample& ps = pattern[s];
    out.off_centre[size_t(s)] = thin && (ps.lens.x() != 0 || ps.lens.y() != 0);
    for (int u = 0; u < tile_w; ++u)
      column_x[size_t(u) * per_pixel + s] = float((tile.x0 + u + ps.du - intrinsics.cx) * inv_fx);
    for (int v = 0; v < tile_h; ++v)
      row_y[size_t(v) * per_pixel + s] = float((tile.y0 + v + ps.dv - intrinsics.cy) * inv_fy);
  }
  if (distorted)
    out.area_scale.assign(padded, 0.0f);
  else
    out.area_scale.clear();
  float* __restrict x = out.x.data();
  float* __restrict y = out.y.data();
  size_t i = 0;
  for (int v = tile.y0; v < tile.y1; ++v)
    for (int u = tile.x0; u < tile.x1; ++u)
      for (int s = 0; s < per_pixel; ++s, ++i) {
        pixel[i] = v * width + u;
        sample[i] = uint16_t(s);
        weight[i] = float(pattern[s].weight);
        if (!distorted) {
          x[i] = column_x[size_t(u - tile.x0) * per_pixel + s];
          y[i] = row_y[size_t(v - tile.y0) * per_pixel + s];
        } else {
          const PixelSample& ps = pattern[s];
          const Eigen::Vector2d xy =
              ps.du == 0 && ps.dv == 0 ? lens.undistort_pixel(u, v) : lens.undistort(u + ps.du, v + ps.dv);
          x[i] = float(xy.x());
          y[i] = float(xy.y());
          out.area_scale[i] = float(lens.area_scale(xy.x(), xy.y()));
        }
      }
  for (; i < padded; ++i) pixel[i] = 0, sample[i] = 0, weight[i] = 0.0f;
}

ThinLensRay thin_lens_ray(const Lens& lens, float x, float y, const Eigen::Vector2d& lens_point) {
  const float aperture_r = float(lens.aperture_radius_m()), focus = float(lens.focus_distance_m());
  const Eigen::Vector3f focus_point = Eigen::Vector3f(x, y, 1.0f) * focus;
  const Eigen::Vector3f origin(float(lens_point.x()) * aperture_r, float(lens_point.y()) * aperture_r, 0.0f);
  const Eigen::Vector3f to_focus = focus_point - origin;
  return {origin, to_focus.normalized(), focus_point.norm() - to_focus.norm()};
}

}  // namespace tof
