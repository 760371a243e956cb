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

IndirectFilterSettings with_window(IndirectFilterSettings s, double sigma_px) {
  if (sigma_px < 0.35) {  // a neighbour's weight would be below 2e-2 of the pixel's
    s.sigma_px = 0, s.stride = 1, s.grid_px = 1;
    return s;
  }
  s.sigma_px = sigma_px;
  // About two samples per sigma, an odd stride, so that each sample's box average is centred on
  // it; 3 from sigma 3 on (a 3 x 3 mean is far finer than the window).
  s.stride = std::max(s.sigma_px >= 3 ? 3 : 1, 2 * int(std::lround((s.sigma_px / 2 - 1) / 2)) + 1);
  // Models about every sigma / 2 pixels: each holds over its window (two sigmas), and a pixel
  // takes those at most that far away.
  s.grid_px = std::max(s.stride, s.sigma_px >= 1.5 ? std::max(2, int(std::lround(s.sigma_px / 2))) : 1);
  return s;
}

IndirectFilterSettings indirect_filter_for(int paths, double sigma_at_32_paths, double max_sigma_px) {
  const double sigma = sigma_at_32_paths * std::sqrt(32.0 / std::max(1, paths));
  return with_window({}, std::min(sigma, max_sigma_px));  // (max_sigma_px is at least 0.35)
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
  int squarings = 4;   // (n_p . n_q)^(2^squarings) weighs a neighbour's normal
  float focal_px = 1;  // the lens's: a pixel's footprint on a surface facing the camera is distance / focal_px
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

// Values over the image, each at a point: a pixel's surface point, or (box averages) the
// centroid of the points averaged (3 per pixel; empty: the pixels' own).
struct Samples {
  std::vector<float> values;     // pixel-major
  std::vector<float> centroids;  // 3 per pixel, or empty
};

// Coordinates on a pixel's tangent plane: the local models are quadratics over the surface
// (metres along two tangents, in units of the window's reach there), not over the image, whose
// perspective compresses a slanted surface's far side (a grazing floor or corridor wall spans
// metres in a few pixels).
struct SurfaceFrame {
  Eigen::Vector3f origin = Eigen::Vector3f::Zero(), t1 = Eigen::Vector3f::UnitX(), t2 = Eigen::Vector3f::UnitY();
  float per_unit = 1;  // 1 / (the reach in metres on a surface facing the camera)

  SurfaceFrame() = default;
  SurfaceFrame(const Surfel& s, float reach_px, float focal_px) : origin(s.position) {
    const Eigen::Vector3f helper = std::abs(s.normal.x()) < 0.9f ? Eigen::Vector3f::UnitX() : Eigen::Vector3f::UnitY();
    t1 = s.normal.cross(helper).normalized();
    t2 = s.normal.cross(t1);
    per_unit = focal_px / std::max(1e-9f, reach_px * s.position.norm());
  }
  std::pair<float, float> at(const Eigen::Vector3f& p) const {
    const Eigen::Vector3f d = p - origin;
    return {t1.dot(d) * per_unit, t2.dot(d) * per_unit};
  }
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

  // The fitted model of every channel: `terms` (6, 3 or 1) coefficients per channel into
  // `theta` [term * channels + c]; returns the terms.
  int solve(float* theta) const {
    const Eigen::Matrix<double, kTerms, kTerms> m =
        moments.selfadjointView<Eigen::Lower>().toDenseMatrix().cast<double>();
    if (solved<kTerms>(m, theta)) return kTerms;
    if (solved<3>(m.topLeftCorner<3, 3>(), theta)) return 3;
    for (size_t c = 0; c < channels; ++c) theta[c] = sums[c] / moments(0, 0);
    return 1;
  }

 private:
  // theta = M^-1 sums for the first N terms, or false where M is singular or the fit would
  // be too noisy: its intercept's variance is (M^-1)_00 sum(w) times the weighted mean's (for
  // samples of equal noise, to first order), large where the window is one-sided or thin (a
  // crease seen at a grazing angle, the image's border); a fit is taken where that is at most
  // kMaxNoiseGain, twice the mean's noise.
  static constexpr double kMaxNoiseGain = 4.0;
  template <int N>
  bool solved(const Eigen::Matrix<double, N, N>& m, float* theta) const {
    const Eigen::LDLT<Eigen::Matrix<double, N, N>> ldlt(m);
    if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) return false;
    if (!(ldlt.vectorD().minCoeff() > 1e-7 * m(0, 0))) return false;
    const Eigen::Matrix<double, N, N> inverse = ldlt.solve(Eigen::Matrix<double, N, N>::Identity());
    if (!(inverse(0, 0) * m(0, 0) <= kMaxNoiseGain)) return false;
    for (int k = 0; k < N; ++k)
      for (size_t c = 0; c < channels; ++c) {
        double a = 0;
        for (int j = 0; j < N; ++j) a += inverse(k, j) * double(sums[size_t(j) * channels + c]);
        theta[size_t(k) * channels + c] = float(a);
      }
    return true;
  }
};

// A fitted local model, evaluated at (du, dv) from its centre in units of the reach: the value
// of every channel into `out` (added, times `weight`).
void add_model(const float* theta, int terms, size_t channels, float du, float dv, float weight, float* out) {
  const float x[LocalFit::kTerms] = {1, du, dv, du * du, du * dv, dv * dv};
  for (int k = 0; k < terms; ++k) {
    const float wx = weight * x[k];
    const float* t = theta + size_t(k) * channels;
    for (size_t c = 0; c < channels; ++c) out[c] += wx * t[c];
  }
}

// Adds the neighbours of pixel (u, v) in `window` to `fit`, at their coordinates in `frame`;
// returns how many it took.
int add_window(LocalFit& fit, const FilterInput& in, const Samples& samples, const Window& window, int u, int v,
               const SurfaceFrame& frame) {
  const Surfel& s = in.surfels[size_t(v) * size_t(in.width) + size_t(u)];
  const float* centroids = samples.centroids.empty() ? nullptr : samples.centroids.data();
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
      const auto [a, b] =
          frame.at(centroids ? Eigen::Vector3f(centroids[3 * q], centroids[3 * q + 1], centroids[3 * q + 2])
                             : in.surfels[q].position);
      // The same Gaussian over the surface: on a slanted surface the window's pixels reach
      // further, and only as far as the surface facing the camera would is taken.
      const float on_surface = std::exp(-0.5f * (a * a + b * b));
      if (!(w * on_surface > 1e-6f)) continue;
      fit.add(w * on_surface, a, b, &samples.values[q * in.channels]);
      ++taken;
    }
  }
  return taken;
}

// One pixel's model: over the `coarse` window of box averages, or, where that finds too few
// samples on the pixel's surface for a quadratic (a small object or part, a narrow strip, a
// tiny image), over every pixel of its neighbourhood (`fine`, of the raw values) instead.
// Returns the model's terms (its coefficients into `theta`).
int fit_pixel(LocalFit& fit, const FilterInput& in, const Samples& coarse_samples, const Window& coarse,
              const Samples& raw, const Window& fine, int u, int v, float* theta, SurfaceFrame& frame) {
  // Coordinates in units of the reach: a well-conditioned fit.
  frame = SurfaceFrame(in.surfels[size_t(v) * size_t(in.width) + size_t(u)], float(coarse.reach), in.focal_px);
  fit.clear();
  const int taken = add_window(fit, in, coarse_samples, coarse, u, v, frame);
  if (taken < 2 * LocalFit::kTerms && coarse.stride > 1) {
    fit.clear();
    add_window(fit, in, raw, fine, u, v, frame);
  }
  return fit.solve(theta);
}

// How far from its centre a grid pixel's model serves, squared, in units of its reach (two
// sigmas): one sigma.
constexpr float kModelReach2 = 0.25f;

// Whether pixel q may take the model fitted at pixel g: the same surface, facing alike, near
// g's tangent plane (as a box average's neighbours).
bool shares_surface(const Surfel& g, const Surfel& q) {
  return g.object >= 0 && q.object == g.object && q.part == g.part && g.normal.dot(q.normal) > 0.9f &&
         std::abs(g.normal.dot(q.position - g.position)) < 3 * g.tolerance_m;
}

// The filtered values of every pixel into `out` (pixel-major). The local models are fitted at
// the pixels of a grid `grid_px` apart (each model holds over its whole window, a few spacings
// wide) and every pixel takes the bilinear blend of the models of the grid's four pixels
// around it that lie on its surface, evaluated at its own position; a pixel with none of
// them on its surface (a thin part, a small object) is fitted on its own. At a spacing of 5 this
// fits one pixel in 25 instead of each.
void fit_all(const FilterInput& in, const Samples& coarse_samples, const Window& coarse, const Samples& raw,
             const Window& fine, int grid_px, std::vector<float>& out) {
  const int stride = std::max(1, grid_px);
  const size_t channels = in.channels, model_size = LocalFit::kTerms * channels;
  // Grid columns and rows: every stride-th pixel, and the last.
  auto grid = [&](int size) {
    std::vector<int> at;
    for (int x = 0; x < size; x += stride) at.push_back(x);
    if (at.back() != size - 1) at.push_back(size - 1);
    return at;
  };
  const std::vector<int> columns = grid(in.width), rows = grid(in.height);
  const size_t row_count = rows.size();
  auto surfel = [&](int u, int v) -> const Surfel& { return in.surfels[size_t(v) * size_t(in.width) + size_t(u)]; };
  // Each band between two grid rows fits the models of both (a row's models twice: the bands
  // run in parallel without sharing).
  tbb::parallel_for(size_t(0), row_count > 1 ? row_count - 1 : size_t(1), [&](size_t band) {
    LocalFit fit(channels);
    const size_t top = band, bottom = std::min(band + 1, row_count - 1);
    std::vector<float> theta(2 * columns.size() * model_size);
    std::vector<int> terms(2 * columns.size(), 0);
    std::vector<SurfaceFrame> frames(2 * columns.size());
    for (size_t r = 0; r < 2; ++r) {
      const int v = rows[r == 0 ? top : bottom];
      for (size_t k = 0; k < columns.size(); ++k)
        if (surfel(columns[k], v).object >= 0)
          terms[r * columns.size() + k] =
              fit_pixel(fit, in, coarse_samples, coarse, raw, fine, columns[k], v,
                        &theta[(r * columns.size() + k) * model_size], frames[r * columns.size() + k]);
    }
    std::vector<float> own(model_size);
    SurfaceFrame own_frame;
    const int v_begin = band == 0 ? rows[top] : rows[top] + 1, v_end = rows[bottom];
    for (int v = v_begin; v <= v_end; ++v) {
      const float fy = rows[bottom] > rows[top] ? float(v - rows[top]) / float(rows[bottom] - rows[top]) : 0.0f;
      for (size_t k = 0; k + 1 < columns.size() || (k == 0 && columns.size() == 1); ++k) {
        const size_t k1 = std::min(k + 1, columns.size() - 1);
        const int u_begin = k == 0 ? 0 : columns[k] + 1, u_end = columns[k1];
        for (int u = u_begin; u <= u_end; ++u) {
          const size_t p = size_t(v) * size_t(in.width) + size_t(u);
          const Surfel& s = in.surfels[p];
          if (s.object < 0) continue;  // nothing hit: no light of any kind
          float* value = &out[p * channels];
          const float fx = columns[k1] > columns[k] ? float(u - columns[k]) / float(columns[k1] - columns[k]) : 0.0f;
          const struct {
            size_t model;
            int gu, gv;
            float weight;
          } corners[4] = {{k, columns[k], rows[top], (1 - fx) * (1 - fy)},
                          {k1, columns[k1], rows[top], fx * (1 - fy)},
                          {columns.size() + k, columns[k], rows[bottom], (1 - fx) * fy},
                          {columns.size() + k1, columns[k1], rows[bottom], fx * fy}};
          // A corner's model serves where it is on the pixel's surface and the pixel lies within
          // a sigma of it over the surface (a few pixels on a grazing surface are metres: a
          // quadratic extrapolated that far is no estimate).
          bool usable[4];
          float total = 0;
          for (int i = 0; i < 4; ++i) {
            const auto& c = corners[i];
            usable[i] = false;
            if (!(c.weight > 0) || terms[c.model] == 0 || !shares_surface(surfel(c.gu, c.gv), s)) continue;
            const auto [a, b] = frames[c.model].at(s.position);
            usable[i] = a * a + b * b <= kModelReach2;
            if (usable[i]) total += c.weight;
          }
          if (!(total > 1e-3f)) {  // no grid model on this surface: its own
            const int n = fit_pixel(fit, in, coarse_samples, coarse, raw, fine, u, v, own.data(), own_frame);
            add_model(own.data(), n, channels, 0, 0, 1, value);
            continue;
          }
          for (int i = 0; i < 4; ++i)
            if (usable[i]) {
              const auto& c = corners[i];
              const auto [a, b] = frames[c.model].at(s.position);
              add_model(&theta[c.model * model_size], terms[c.model], channels, a, b, c.weight / total, value);
            }
        }
      }
    }
  });
}

// Each pixel's values averaged over its stride x stride neighbourhood on the same surface, so
// that a window sampled every stride-th pixel still counts every pixel's paths. Where the
// neighbourhood is cut (an edge, the image's border) the average belongs to the centroid of
// what it took, not to the pixel: the fit places it there, so that a gradient stays unbiased.
Samples box_average(const FilterInput& in, const std::vector<float>& values, int stride) {
  Samples out{std::vector<float>(values.size()), std::vector<float>(3 * in.surfels.size(), 0.0f)};
  std::vector<float>& averaged = out.values;
  const int half = stride / 2;
  tbb::parallel_for(0, in.height, [&](int v) {
    std::vector<float> sum(in.channels);
    for (int u = 0; u < in.width; ++u) {
      const size_t p = size_t(v) * size_t(in.width) + size_t(u);
      const Surfel& s = in.surfels[p];
      std::fill(sum.begin(), sum.end(), 0.0f);
      int count = 0;
      Eigen::Vector3f position_sum = Eigen::Vector3f::Zero();
      for (int y = std::max(0, v - half); y <= std::min(in.height - 1, v - half + stride - 1); ++y)
        for (int x = std::max(0, u - half); x <= std::min(in.width - 1, u - half + stride - 1); ++x) {
          const size_t q = size_t(y) * size_t(in.width) + size_t(x);
          const Surfel& n = in.surfels[q];
          if (n.object != s.object || n.part != s.part || !(s.normal.dot(n.normal) > 0.9f) ||
              !(std::abs(s.normal.dot(n.position - s.position)) < 3 * s.tolerance_m))
            continue;
          for (size_t c = 0; c < in.channels; ++c) sum[c] += values[q * in.channels + c];
          ++count, position_sum += n.position;
        }
      for (size_t c = 0; c < in.channels; ++c)
        averaged[p * in.channels + c] = count ? sum[c] / float(count) : values[p * in.channels + c];
      const Eigen::Vector3f centroid = count ? Eigen::Vector3f(position_sum / float(count)) : s.position;
      for (int k = 0; k < 3; ++k) out.centroids[3 * p + size_t(k)] = centroid[k];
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
  const FilterInput in{surfels,
                       width,
                       height,
                       channels,
                       std::max(0, int(std::lround(std::log2(std::max(1.0, settings.normal_power))))),
                       float(lens.intrinsics().fx)};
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
  fit_all(in, stride > 1 ? box_average(in, raw.values, stride) : raw, coarse, raw, fine, settings.grid_px, fitted);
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
