#include "tof/scene/light_profile.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace tof {
namespace {

// The interval of an ascending grid that holds x (clamped to the grid), and the weight of its
// upper end.
std::pair<size_t, double> bracket(const std::vector<double>& grid, double x) {
  const size_t hi = size_t(std::upper_bound(grid.begin(), grid.end(), x) - grid.begin());
  if (hi == 0) return {0, 0.0};
  if (hi >= grid.size()) return {grid.size() - 2, 1.0};
  const double w = (x - grid[hi - 1]) / (grid[hi] - grid[hi - 1]);
  return {hi - 1, w};
}

}  // namespace

LightProfile::LightProfile(std::vector<double> theta_deg, std::vector<double> phi_deg, std::vector<double> values)
    : values_(std::move(values)) {
  if (theta_deg.size() < 2) throw std::invalid_argument("needs at least two polar angles");
  if (theta_deg.front() != 0) throw std::invalid_argument("the polar angles must start at 0 (the light's axis)");
  for (size_t i = 1; i < theta_deg.size(); ++i)
    if (!(theta_deg[i] > theta_deg[i - 1])) throw std::invalid_argument("the polar angles must increase");
  if (theta_deg.back() > 180) throw std::invalid_argument("the polar angles must be at most 180 degrees");
  for (size_t i = 0; i < phi_deg.size(); ++i) {
    if (phi_deg[i] < 0 || phi_deg[i] >= 360) throw std::invalid_argument("the azimuths must be in [0, 360) degrees");
    if (i > 0 && !(phi_deg[i] > phi_deg[i - 1])) throw std::invalid_argument("the azimuths must increase");
  }
  const size_t columns = std::max<size_t>(1, phi_deg.size());
  if (values_.size() != theta_deg.size() * columns)
    throw std::invalid_argument("needs " + std::to_string(theta_deg.size() * columns) +
                                " values (polar angles x azimuths), got " + std::to_string(values_.size()));
  for (const double v : values_)
    if (!std::isfinite(v) || v < 0) throw std::invalid_argument("the intensities must be finite and >= 0");
  if (std::all_of(values_.begin(), values_.end(), [](double v) { return v == 0; }))
    throw std::invalid_argument("the intensities must not all be 0");
  for (const double t : theta_deg) theta_rad_.push_back(t * M_PI / 180);
  for (const double p : phi_deg) phi_rad_.push_back(p * M_PI / 180);
  // Integral of p sin(theta) over theta in [0, theta_max] and phi, by the midpoint rule on a
  // grid far finer than the table (error below 1e-6 of the integral for smooth tables).
  const int n_theta = 4096, n_phi = phi_rad_.size() > 1 ? 1024 : 1;
  const double d_theta = theta_rad_.back() / n_theta;
  for (int i = 0; i < n_theta; ++i) {
    const double theta = (i + 0.5) * d_theta;
    double ring = 0;
    for (int j = 0; j < n_phi; ++j) ring += at(theta, (j + 0.5) * 2 * M_PI / n_phi) / n_phi;
    integral_sr_ += ring * 2 * M_PI * std::sin(theta) * d_theta;
  }
}

double LightProfile::at(double theta, double phi) const {
  if (theta > theta_rad_.back()) return 0.0;
  const auto [i, w] = bracket(theta_rad_, theta);
  const size_t columns = std::max<size_t>(1, phi_rad_.size());
  auto row = [&](size_t r) {
    const double* v = values_.data() + r * columns;
    if (phi_rad_.size() <= 1) return v[0];
    // Periodic in phi: between the last azimuth and the first one plus 360 degrees.
    size_t j = size_t(std::upper_bound(phi_rad_.begin(), phi_rad_.end(), phi) - phi_rad_.begin());
    const size_t lo = j == 0 ? columns - 1 : j - 1, hi = j % columns;
    const double lo_phi = j == 0 ? phi_rad_.back() - 2 * M_PI : phi_rad_[lo];
    const double hi_phi = j == columns ? phi_rad_[0] + 2 * M_PI : phi_rad_[hi];
    const double u = (phi - lo_phi) / (hi_phi - lo_phi);
    return v[lo] * (1 - u) + v[hi] * u;
  };
  return row(i) * (1 - w) + row(i + 1) * w;
}

float LightProfile::operator()(float x, float y, float z) const {
  const double theta = std::acos(std::clamp(double(z), -1.0, 1.0));
  double phi = std::atan2(double(y), double(x));
  if (phi < 0) phi += 2 * M_PI;
  return float(at(theta, phi));
}

}  // namespace tof
