#include "image_stats.h"

#include <algorithm>
#include <cmath>

namespace tof {

ValueRange percentile_range(const ImageValues& image, double lower_pct, double upper_pct, bool symmetric) {
  std::vector<float> finite;
  finite.reserve(image.values.size());
  for (float x : image.values)
    if (std::isfinite(x)) finite.push_back(x);
  ValueRange r;
  if (finite.empty()) return r;
  // Nearest rank: the smallest value with at least p% of the values at or below it.
  auto at = [&](double pct) {
    const double rank = std::ceil(std::clamp(pct, 0.0, 100.0) / 100.0 * double(finite.size()));
    const size_t k = size_t(std::clamp(rank - 1, 0.0, double(finite.size() - 1)));
    std::nth_element(finite.begin(), finite.begin() + long(k), finite.end());
    return finite[k];
  };
  r.low = at(lower_pct);
  r.high = at(upper_pct);
  if (symmetric) {
    const float m = std::max(std::fabs(r.low), std::fabs(r.high));
    r.low = -m, r.high = m;
  }
  if (!(r.high > r.low)) r.high = r.low + 1;
  return r;
}

PixelRect PixelRect::spanning(int ua, int va, int ub, int vb, int width, int height) {
  PixelRect r;
  r.x0 = std::clamp(std::min(ua, ub), 0, width);
  r.x1 = std::clamp(std::max(ua, ub) + 1, 0, width);
  r.y0 = std::clamp(std::min(va, vb), 0, height);
  r.y1 = std::clamp(std::max(va, vb) + 1, 0, height);
  return r;
}

namespace {

template <class Fn>
void for_each_pixel(const ImageValues& image, const PixelRect& region, Fn&& fn) {
  for (int y = std::max(0, region.y0); y < std::min(image.height, region.y1); ++y)
    for (int x = std::max(0, region.x0); x < std::min(image.width, region.x1); ++x)
      fn(size_t(y) * size_t(image.width) + size_t(x));
}

}  // namespace

RegionStats region_stats(const ImageValues& image, const uint8_t* valid, const PixelRect& region) {
  RegionStats s;
  if (image.components != 1) return s;
  size_t valid_count = 0;
  double mean = 0, m2 = 0;  // Welford: exact enough for a million float values
  for_each_pixel(image, region, [&](size_t p) {
    ++s.pixels;
    if (valid && valid[p]) ++valid_count;
    const float x = image.values[p];
    if (!std::isfinite(x)) return;
    ++s.finite;
    const double d = x - mean;
    mean += d / double(s.finite);
    m2 += d * (x - mean);
  });
  s.mean = mean;
  s.sigma = s.finite > 1 ? std::sqrt(m2 / double(s.finite - 1)) : 0.0;
  if (s.pixels > 0) s.valid_share = double(valid ? valid_count : s.finite) / double(s.pixels);
  return s;
}

Histogram region_histogram(const ImageValues& image, const PixelRect& region, ValueRange range, int bins) {
  Histogram h;
  h.counts.assign(size_t(std::max(1, bins)), 0.0f);
  if (image.components != 1 || !(range.high > range.low)) return h;
  const double scale = double(h.counts.size()) / (double(range.high) - double(range.low));
  for_each_pixel(image, region, [&](size_t p) {
    const float x = image.values[p];
    if (!std::isfinite(x)) return;
    if (x < range.low) {
      ++h.below;
    } else if (x > range.high) {
      ++h.above;
    } else {
      const size_t bin = std::min(h.counts.size() - 1, size_t((double(x) - range.low) * scale));
      h.counts[bin] += 1;
    }
  });
  return h;
}

}  // namespace tof
