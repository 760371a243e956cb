#include "tof/render/indirect_filter.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <tbb/parallel_for.h>

namespace tof {

IndirectFilterSettings indirect_filter_for(int paths) {
  IndirectFilterSettings s;
  s.sigma_px = 4.0 * std::sqrt(32.0 / std::max(1, paths));
  if (s.sigma_px < 0.35) s.sigma_px = 0;  // a neighbour's weight would be below 2e-2 of the pixel's
  s.sigma_px = std::min(s.sigma_px, 12.0);
  s.stride = s.sigma_px > 4.5 ? 3 : s.sigma_px > 2 ? 2 : 1;
  return s;
}

namespace {

// What the filter needs of each pixel: where its surface point is (camera frame), how the
// surface faces, and which surface it is.
struct Surfel {
  Eigen::Vector3f position;
  Eigen::Vector3f normal;
  int32_t object = -1, part = -1;
  float tolerance_m = 0;  // the plane distance that halves a neighbour's weight
};

}  // namespace

void filter_indirect_taps(Frame& traced, const Frame& exact, const Lens& lens, const IndirectFilterSettings& settings) {
  if (!(settings.sigma_px > 0)) return;
  const int width = lens.intrinsics().width, height = lens.intrinsics().height;
  const size_t pixels = size_t(width) * size_t(height);
  // The tap channels, each as (filtered) traced and exact.
  std::vector<float*> taps;
  std::vector<const float*> exact_taps;
  for (int i = 0; traced.channels.count("tap_a_" + std::to_string(i)); ++i) {
    for (const std::string& name : {"tap_a_" + std::to_string(i), "tap_b_" + std::to_string(i)}) {
      taps.push_back(traced.channels.at(name).data<float>());
      exact_taps.push_back(exact.channels.at(name).data<float>());
    }
  }
  if (taps.empty()) return;
  const size_t channels = taps.size();

  const float* distance = traced.channels.at("gt_distance").data<float>();
  const float* normal = traced.channels.at("gt_normal").data<float>();
  const int32_t* object = traced.channels.at("object_id").data<int32_t>();
  const int32_t* part = traced.channels.at("part_id").data<int32_t>();
  std::vector<Surfel> surfels(pixels);
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u) {
      const size_t p = size_t(v) * size_t(width) + size_t(u);
      Surfel& s = surfels[p];
      if (!(distance[p] > 0) || object[p] < 0) continue;
      s.position = lens.chief_ray(u, v) * distance[p];
      s.normal = Eigen::Vector3f(normal[3 * p], normal[3 * p + 1], normal[3 * p + 2]);
      s.object = object[p], s.part = part[p];
      s.tolerance_m = float(settings.plane_tolerance_m + settings.plane_tolerance_per_m * distance[p]);
    }
  // The sampled paths' taps, traced minus exact, pixel-major (a neighbour's channels in one line).
  std::vector<float> indirect(channels * pixels);
  for (size_t c = 0; c < channels; ++c)
    for (size_t p = 0; p < pixels; ++p) indirect[p * channels + c] = taps[c][p] - exact_taps[c][p];

  const int stride = std::max(1, settings.stride);
  if (stride > 1) {
    // The window samples every stride-th pixel: each sample first averages its own
    // stride x stride neighbourhood on the same surface, so that every pixel's paths count.
    std::vector<float> averaged(indirect.size());
    const int half = stride / 2;
    tbb::parallel_for(0, height, [&](int v) {
      std::vector<float> sum(channels);
      for (int u = 0; u < width; ++u) {
        const size_t p = size_t(v) * size_t(width) + size_t(u);
        const Surfel& s = surfels[p];
        std::fill(sum.begin(), sum.end(), 0.0f);
        int count = 0;
        for (int y = std::max(0, v - half); y <= std::min(height - 1, v - half + stride - 1); ++y)
          for (int x = std::max(0, u - half); x <= std::min(width - 1, u - half + stride - 1); ++x) {
            const size_t q = size_t(y) * size_t(width) + size_t(x);
            const Surfel& n = surfels[q];
            if (n.object != s.object || n.part != s.part || !(s.normal.dot(n.normal) > 0.9f) ||
                !(std::abs(s.normal.dot(n.position - s.position)) < 3 * s.tolerance_m))
              continue;
            for (size_t c = 0; c < channels; ++c) sum[c] += indirect[q * channels + c];
            ++count;
          }
        for (size_t c = 0; c < channels; ++c)
          averaged[p * channels + c] = count ? sum[c] / float(count) : indirect[p * channels + c];
      }
    });
    indirect.swap(averaged);
  }
  const int reach = std::max(1, int(std::ceil(settings.reach_sigmas * settings.sigma_px / stride))) * stride;
  // The spatial Gaussian over the window, once.
  const int side = 2 * reach / stride + 1;
  std::vector<float> spatial(size_t(side) * size_t(side));
  for (int j = 0; j < side; ++j)
    for (int i = 0; i < side; ++i) {
      const double du = double(i * stride - reach), dv = double(j * stride - reach);
      spatial[size_t(j) * size_t(side) + size_t(i)] =
          float(std::exp(-(du * du + dv * dv) / (2.0 * settings.sigma_px * settings.sigma_px)));
    }
  // facing^power by squaring: power is 2^k.
  const int squarings = std::max(0, int(std::lround(std::log2(std::max(1.0, settings.normal_power)))));
  tbb::parallel_for(0, height, [&](int v) {
    std::vector<float> sums(3 * channels);
    for (int u = 0; u < width; ++u) {
      const size_t p = size_t(v) * size_t(width) + size_t(u);
      const Surfel& s = surfels[p];
      if (s.object < 0) continue;  // nothing hit: no light of any kind
      // Weighted least squares of each channel over the neighbours: value = a + b du + c dv;
      // a is the estimate (a linear trend, such as the rise of multipath towards a corner, is
      // kept even where the window is cut by an edge).
      float m00 = 0, m01 = 0, m02 = 0, m11 = 0, m12 = 0, m22 = 0;  // the moments of (1, du, dv)
      std::fill(sums.begin(), sums.end(), 0.0f);
      for (int dv = -reach; dv <= reach; dv += stride) {
        const int y = v + dv;
        if (y < 0 || y >= height) continue;
        const float* spatial_row = &spatial[size_t((dv + reach) / stride) * size_t(side)];
        for (int du = -reach; du <= reach; du += stride) {
          const int x = u + du;
          if (x < 0 || x >= width) continue;
          const size_t q = size_t(y) * size_t(width) + size_t(x);
          const Surfel& n = surfels[q];
          if (n.object != s.object || n.part != s.part) continue;
          float facing = s.normal.dot(n.normal);
          if (!(facing > 0)) continue;
          const float off_plane = s.normal.dot(n.position - s.position) / s.tolerance_m;
          if (!(std::abs(off_plane) < 3.0f)) continue;  // a weight below 1e-4
          for (int k = 0; k < squarings; ++k) facing *= facing;
          const float w = spatial_row[(du + reach) / stride] * std::exp(-off_plane * off_plane) * facing;
          if (!(w > 1e-6f)) continue;
          const float wu = w * float(du), wv = w * float(dv);
          m00 += w, m01 += wu, m02 += wv, m11 += wu * float(du), m12 += wu * float(dv), m22 += wv * float(dv);
          const float* value = &indirect[q * channels];
          for (size_t c = 0; c < channels; ++c) {
            sums[3 * c] += w * value[c], sums[3 * c + 1] += wu * value[c], sums[3 * c + 2] += wv * value[c];
          }
        }
      }
      // The intercept of the fit: row 0 of the inverse moments. Where the neighbours lie on a
      // line (a thin part), the fit has no unique slope: their weighted mean instead.
      Eigen::Matrix3d moments;
      moments << m00, m01, m02, m01, m11, m12, m02, m12, m22;
      const Eigen::FullPivLU<Eigen::Matrix3d> lu(moments);
      const bool fit = lu.rank() == 3 && std::abs(moments.determinant()) > 1e-9 * std::pow(moments(0, 0), 3);
      const Eigen::Vector3d row =
          fit ? Eigen::Vector3d(lu.inverse().row(0).transpose()) : Eigen::Vector3d(1.0 / moments(0, 0), 0.0, 0.0);
      for (size_t c = 0; c < channels; ++c)
        taps[c][p] =
            exact_taps[c][p] + float(row[0] * sums[3 * c] + row[1] * sums[3 * c + 1] + row[2] * sums[3 * c + 2]);
    }
  });
}

}  // namespace tof
