#include "tof/render/indirect_filter.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <tbb/parallel_for.h>

#include "tof/core/channel_id.h"

namespace tof {

IndirectFilterSettings indirect_filter_for(int paths, double sigma_at_32_paths, double max_sigma_px) {
  IndirectFilterSettings s;
  s.sigma_px = sigma_at_32_paths * std::sqrt(32.0 / std::max(1, paths));
  if (s.sigma_px < 0.35) return {};  // a neighbour's weight would be below 2e-2 of the pixel's
  s.sigma_px = std::min(s.sigma_px, max_sigma_px);
  // About two samples per sigma, an odd stride, so that each sample's box average is centred on it.
  s.stride = std::max(1, 2 * int(std::lround((s.sigma_px / 2 - 1) / 2)) + 1);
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

// The image and the per-pixel values being fitted (pixel-major: a pixel's channels in one line).
struct FilterInput {
  const std::vector<Surfel>& surfels;
  int width = 0, height = 0;
  size_t channels = 0;
  int squarings = 4;  // (n_p . n_q)^(2^squarings) weighs a neighbour's normal
};

// A window: a spatial Gaussian of sigma_px sampled every `stride` pixels out to `reach`.
struct Window {
  int stride = 1, reach = 1, side = 3;
  std::vector<float> spatial;  // side x side

  Window(double sigma_px, int stride_px, double reach_sigmas, int max_reach_px = 1 << 20)
      : stride(std::max(1, stride_px)) {
    reach = std::max(1, std::min(max_reach_px / stride, int(std::ceil(reach_sigmas * sigma_px / stride)))) * stride;
    side = 2 * reach / stride + 1;
    spatial.resize(size_t(side) * size_t(side));
    for (int j = 0; j < side; ++j)
      for (int i = 0; i < side; ++i) {
        const double du = double(i * stride - reach), dv = double(j * stride - reach);
        spatial[size_t(j) * size_t(side) + size_t(i)] =
            float(std::exp(-(du * du + dv * dv) / (2.0 * sigma_px * sigma_px)));
      }
  }
};

// A neighbour's weight relative to the spatial one: zero on another object, part or a surface
// facing away, a Gaussian of its distance off the pixel's tangent plane, (n_p . n_q)^power.
float surface_weight(const Surfel& s, const Surfel& n, int squarings) {
  if (n.object != s.object || n.part != s.part) return 0;
  float facing = s.normal.dot(n.normal);
  if (!(facing > 0)) return 0;
  const float off_plane = s.normal.dot(n.position - s.position) / s.tolerance_m;
  if (!(std::abs(off_plane) < 3.0f)) return 0;  // a weight below 1e-4
  for (int k = 0; k < squarings; ++k) facing *= facing;
  // 1 / (1 + x^2 + x^4 / 2 + x^6 / 6): exp(-x^2) to 2 % out to x = 1, without a call per neighbour.
  const float x2 = off_plane * off_plane;
  return facing / (1.0f + x2 * (1.0f + x2 * (0.5f + x2 * (1.0f / 6.0f))));
}

// Values over the image, each at a position: a pixel's own, or (box averages) the centroid of
// the pixels averaged, as an offset from the pixel (du, dv per pixel; empty: none).
struct Samples {
  std::vector<float> values;   // pixel-major
  std::vector<float> offsets;  // 2 per pixel, or empty
};

// One pixel's weighted least squares fit of every channel, value = theta . x, over the basis
// x = (1, du, dv, du^2, du dv, dv^2), du and dv in units of the window's reach; the intercept
// theta_0 is the estimate. A local quadratic follows light that curves within the window: the
// rise towards a contact or a corner, and the phasor that turns with the camera distance
// across a slanted surface (averaging a turning phasor shortens it, which would read as less
// multipath). Where its moments are singular (a thin part, too few neighbours for the
// curvature) it falls back to the linear fit (1, du, dv), and from there to the weighted mean.
struct LocalFit {
  static constexpr int kTerms = 6;
  Eigen::Matrix<float, kTerms, kTerms> moments;  // sum of w x x^T, its lower triangle
  std::vector<float> sums;                       // sum of w x_k value_c at k * channels + c
  size_t channels;

  explicit LocalFit(size_t channel_count) : sums(kTerms * channel_count), channels(channel_count) {}

  void clear() {
    moments.setZero();
    std::fill(sums.begin(), sums.end(), 0.0f);
  }

  void add(float w, float du, float dv, const float* value) {
    const float x[kTerms] = {1, du, dv, du * du, du * dv, dv * dv};
    float wx[kTerms];
    for (int i = 0; i < kTerms; ++i) wx[i] = w * x[i];
    // By hand: Eigen's rank update does not unroll at this size.
    for (int j = 0; j < kTerms; ++j)
      for (int i = j; i < kTerms; ++i) moments(i, j) += wx[i] * x[j];
    float* sum = sums.data();  // term-major, so that the loop over the channels vectorises
    for (int k = 0; k < kTerms; ++k, sum += channels)
      for (size_t c = 0; c < channels; ++c) sum[c] += wx[k] * value[c];
  }

  // The intercepts of every channel into `out`.
  void intercepts(float* out) const {
    const Eigen::Matrix<double, kTerms, kTerms> m =
        moments.selfadjointView<Eigen::Lower>().toDenseMatrix().cast<double>();
    if (const auto row = intercept_row<kTerms>(m)) return finish<kTerms>(*row, out);
    if (const auto row = intercept_row<3>(m.topLeftCorner<3, 3>())) return finish<3>(*row, out);
    for (size_t c = 0; c < channels; ++c) out[c] = sums[c] / moments(0, 0);
  }

 private:
  // Row 0 of the inverse moments of the first N terms, or nullopt where they are singular.
  template <int N>
  static std::optional<Eigen::Matrix<double, N, 1>> intercept_row(const Eigen::Matrix<double, N, N>& m) {
    const Eigen::LDLT<Eigen::Matrix<double, N, N>> ldlt(m);
    if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) return std::nullopt;
    if (!(ldlt.vectorD().minCoeff() > 1e-7 * m(0, 0))) return std::nullopt;
    return Eigen::Matrix<double, N, 1>(ldlt.solve(Eigen::Matrix<double, N, 1>::Unit(0)));
  }

  template <int N>
  void finish(const Eigen::Matrix<double, N, 1>& row, float* out) const {
    for (size_t c = 0; c < channels; ++c) {
      double a = 0;
      for (int k = 0; k < N; ++k) a += row[k] * double(sums[size_t(k) * channels + c]);
      out[c] = float(a);
    }
  }
};

// Adds the neighbours of pixel (u, v) in `window` to `fit`, positions in units of `unit_px`;
// returns how many it took.
int add_window(LocalFit& fit, const FilterInput& in, const Samples& samples, const Window& window, int u, int v,
               float unit_px) {
  const Surfel& s = in.surfels[size_t(v) * size_t(in.width) + size_t(u)];
  const float* offsets = samples.offsets.empty() ? nullptr : samples.offsets.data();
  const float unit = 1.0f / unit_px;
  int taken = 0;
  for (int dv = -window.reach; dv <= window.reach; dv += window.stride) {
    const int y = v + dv;
    if (y < 0 || y >= in.height) continue;
    const float* spatial_row = &window.spatial[size_t((dv + window.reach) / window.stride) * size_t(window.side)];
    for (int du = -window.reach; du <= window.reach; du += window.stride) {
      const int x = u + du;
      if (x < 0 || x >= in.width) continue;
      const size_t q = size_t(y) * size_t(in.width) + size_t(x);
      const float w = spatial_row[(du + window.reach) / window.stride] * surface_weight(s, in.surfels[q], in.squarings);
      if (!(w > 1e-6f)) continue;
      const float at_u = float(du) + (offsets ? offsets[2 * q] : 0.0f);
      const float at_v = float(dv) + (offsets ? offsets[2 * q + 1] : 0.0f);
      fit.add(w, at_u * unit, at_v * unit, &samples.values[q * in.channels]);
      ++taken;
    }
  }
  return taken;
}

// The fits of every pixel: over the `coarse` window of box averages, or, where that finds too
// few samples on the pixel's surface for a quadratic (a small object or part, a narrow strip,
// a tiny image), over every pixel of its neighbourhood (`fine`, of the raw values) instead.
// Their intercepts into `out` (pixel-major).
void fit_all(const FilterInput& in, const Samples& coarse_samples, const Window& coarse, const Samples& raw,
             const Window& fine, std::vector<float>& out) {
  const float unit_px = float(coarse.reach);  // positions in units of the reach: a well-conditioned fit
  tbb::parallel_for(0, in.height, [&](int v) {
    LocalFit fit(in.channels);
    for (int u = 0; u < in.width; ++u) {
      const size_t p = size_t(v) * size_t(in.width) + size_t(u);
      if (in.surfels[p].object < 0) continue;  // nothing hit: no light of any kind
      fit.clear();
      const int taken = add_window(fit, in, coarse_samples, coarse, u, v, unit_px);
      if (taken < 2 * LocalFit::kTerms && coarse.stride > 1) {
        fit.clear();
        add_window(fit, in, raw, fine, u, v, unit_px);
      }
      fit.intercepts(&out[p * in.channels]);
    }
  });
}

// Each pixel's values averaged over its stride x stride neighbourhood on the same surface, so
// that a window sampled every stride-th pixel still counts every pixel's paths. Where the
// neighbourhood is cut (an edge, the image's border) the average belongs to the centroid of
// what it took, not to the pixel: the fit places it there, so that a gradient stays unbiased.
Samples box_average(const FilterInput& in, const std::vector<float>& values, int stride) {
  Samples out{std::vector<float>(values.size()), std::vector<float>(2 * in.surfels.size(), 0.0f)};
  std::vector<float>& averaged = out.values;
  const int half = stride / 2;
  tbb::parallel_for(0, in.height, [&](int v) {
    std::vector<float> sum(in.channels);
    for (int u = 0; u < in.width; ++u) {
      const size_t p = size_t(v) * size_t(in.width) + size_t(u);
      const Surfel& s = in.surfels[p];
      std::fill(sum.begin(), sum.end(), 0.0f);
      int count = 0, du_sum = 0, dv_sum = 0;
      for (int y = std::max(0, v - half); y <= std::min(in.height - 1, v - half + stride - 1); ++y)
        for (int x = std::max(0, u - half); x <= std::min(in.width - 1, u - half + stride - 1); ++x) {
          const size_t q = size_t(y) * size_t(in.width) + size_t(x);
          const Surfel& n = in.surfels[q];
          if (n.object != s.object || n.part != s.part || !(s.normal.dot(n.normal) > 0.9f) ||
              !(std::abs(s.normal.dot(n.position - s.position)) < 3 * s.tolerance_m))
            continue;
          for (size_t c = 0; c < in.channels; ++c) sum[c] += values[q * in.channels + c];
          ++count, du_sum += x - u, dv_sum += y - v;
        }
      for (size_t c = 0; c < in.channels; ++c)
        averaged[p * in.channels + c] = count ? sum[c] / float(count) : values[p * in.channels + c];
      if (count)
        out.offsets[2 * p] = float(du_sum) / float(count), out.offsets[2 * p + 1] = float(dv_sum) / float(count);
    }
  });
  return out;
}

}  // namespace

void add_filtered_sampled_light(const Frame& guide, const Lens& lens, const IndirectFilterSettings& settings,
                                std::span<const SampledLight> light) {
  const int width = lens.intrinsics().width, height = lens.intrinsics().height;
  const size_t pixels = size_t(width) * size_t(height);
  size_t channels = 0;
  for (const SampledLight& c : light) channels += size_t(c.components);
  if (channels == 0) return;
  auto add_unfiltered = [&] {
    for (const SampledLight& c : light)
      for (size_t k = 0; k < pixels * size_t(c.components); ++k) c.into[k] += c.sampled[k];
  };
  if (!(settings.sigma_px > 0)) return add_unfiltered();

  const float* distance = guide.at(channel::gt_distance);
  const float* normal = guide.at(channel::gt_normal);
  const int32_t* object = guide.at(channel::object_id);
  const int32_t* part = guide.at(channel::part_id);
  const float* reflectivity = settings.by_reflectivity ? guide.find(channel::reflectivity) : nullptr;
  std::vector<Surfel> surfels(pixels);
  // What a pixel's sampled light is divided by before the fit and multiplied by after: its
  // reflectivity (where the surface reflects anything), else 1.
  std::vector<float> albedo(pixels, 1.0f);
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u) {
      const size_t p = size_t(v) * size_t(width) + size_t(u);
      Surfel& s = surfels[p];
      if (!(distance[p] > 0) || object[p] < 0) continue;
      s.position = lens.chief_ray(u, v) * distance[p];
      s.normal = Eigen::Vector3f(normal[3 * p], normal[3 * p + 1], normal[3 * p + 2]);
      s.object = object[p], s.part = part[p];
      s.tolerance_m = float(settings.plane_tolerance_m + settings.plane_tolerance_per_m * distance[p]);
      if (reflectivity && reflectivity[p] > 1e-3f) albedo[p] = reflectivity[p];
    }
  const FilterInput in{surfels, width, height, channels,
                       std::max(0, int(std::lround(std::log2(std::max(1.0, settings.normal_power)))))};
  // The sampled light, pixel-major, per unit reflectivity.
  std::vector<float> sampled(channels * pixels);
  tbb::parallel_for(size_t(0), pixels, [&](size_t p) {
    const float per_albedo = 1.0f / albedo[p];
    size_t at = p * channels;
    for (const SampledLight& c : light)
      for (int k = 0; k < c.components; ++k)
        sampled[at++] = c.sampled[p * size_t(c.components) + size_t(k)] * per_albedo;
  });

  const int stride = std::max(1, settings.stride);
  std::vector<float> fitted(sampled.size(), 0.0f);
  const Samples raw{std::move(sampled), {}};
  const Window coarse(settings.sigma_px, stride, settings.reach_sigmas);
  // The fine window reaches two strides: where the coarse one found too few samples, the
  // surface is no wider than about that.
  const Window fine(settings.sigma_px, 1, settings.reach_sigmas, 2 * stride);
  fit_all(in, stride > 1 ? box_average(in, raw.values, stride) : raw, coarse, raw, fine, fitted);
  tbb::parallel_for(size_t(0), pixels, [&](size_t p) {
    size_t at = p * channels;
    for (const SampledLight& c : light)
      for (int k = 0; k < c.components; ++k, ++at) {
        const size_t q = p * size_t(c.components) + size_t(k);
        // A pixel that hits nothing has no light of any kind (its sampled part is zero).
        c.into[q] += surfels[p].object >= 0 ? fitted[at] * albedo[p] : c.sampled[q];
      }
  });
}

}  // namespace tof
