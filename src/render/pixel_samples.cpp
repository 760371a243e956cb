#include "tof/render/pixel_samples.h"

#include <cmath>
#include <cstdint>
#include <numeric>

namespace tof {

Eigen::Vector2d concentric_disc(double a, double b) {
  const double x = 2 * a - 1, y = 2 * b - 1;
  if (x == 0 && y == 0) return {0, 0};
  double r, phi;
  if (std::abs(x) > std::abs(y)) {
    r = x;
    phi = (M_PI / 4) * (y / x);
  } else {
    r = y;
    phi = M_PI / 2 - (M_PI / 4) * (x / y);
  }
  return {r * std::cos(phi), r * std::sin(phi)};
}

SamplePattern SamplePattern::centre() {
  SamplePattern p;
  p.samples_.push_back(PixelSample{});
  return p;
}

SamplePattern SamplePattern::from_scene(const SamplingDesc& sampling, const SensorDesc& sensor) {
  const int n = sampling.spatial, m = sampling.lens;
  const double side = std::sqrt(sensor.fill_factor);  // the sensitive area is a centred square

  // Weights of the n x n spatial strata, row-major from the top-left.
  std::vector<double> spatial_weight(size_t(n) * n, 1.0);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      double du = ((i + 0.5) / n - 0.5) * side, dv = ((j + 0.5) / n - 0.5) * side;
      double& w = spatial_weight[size_t(j) * n + i];
      if (sampling.weights == SampleWeights::gaussian)
        w = std::exp(-(du * du + dv * dv) / (2 * sampling.gaussian_sigma_px * sampling.gaussian_sigma_px));
      else if (sampling.weights == SampleWeights::matrix)
        w = sampling.weight_matrix[size_t(j) * n + i];
    }
  const double total = std::accumulate(spatial_weight.begin(), spatial_weight.end(), 0.0);

  // Every sample gets its own stratum of an (n m) x (n m) grid on the aperture, assigned by a
  // fixed shuffle so that neighbouring pixel positions do not share lens positions.
  const int count = n * n * m * m, side_strata = n * m;
  std::vector<int> stratum(count);
  std::iota(stratum.begin(), stratum.end(), 0);
  uint64_t state = 0x9E3779B97F4A7C15ull;
  for (int i = count - 1; i > 0; --i) {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    std::swap(stratum[i], stratum[(state >> 33) % uint64_t(i + 1)]);
  }

  SamplePattern p;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i)
      for (int l = 0; l < m * m; ++l) {
        PixelSample s;
        s.du = ((i + 0.5) / n - 0.5) * side;
        s.dv = ((j + 0.5) / n - 0.5) * side;
        s.weight = spatial_weight[size_t(j) * n + i] / total / (m * m);
        const int k = stratum[p.samples_.size()];
        s.lens = concentric_disc((k % side_strata + 0.5) / side_strata, (k / side_strata + 0.5) / side_strata);
        p.samples_.push_back(s);
      }
  return p;
}

}  // namespace tof
