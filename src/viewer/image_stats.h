#pragma once
// The numbers the viewer shows about an image: a value range from percentiles (so that a few
// outliers, a flying pixel or a wrapped distance, do not flatten the colours of the rest), and
// the statistics and histogram of a region. Pure functions of the values.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "image_values.h"

namespace tof {

struct ValueRange {
  float low = 0, high = 1;
};

// From the `lower_pct` to the `upper_pct` percentile (nearest rank) of the finite values of a
// one-component image; symmetric about 0 when `symmetric` (the larger magnitude of the two
// ends); [0, 1] without finite values; an empty range widened to [x, x + 1].
ValueRange percentile_range(const ImageValues& image, double lower_pct, double upper_pct, bool symmetric);

struct PixelRect {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // pixels [x0, x1) x [y0, y1)
  // The rectangle between two corner pixels (either order, both included), inside the image.
  static PixelRect spanning(int ua, int va, int ub, int vb, int width, int height);
  size_t pixel_count() const { return x1 > x0 && y1 > y0 ? size_t(x1 - x0) * size_t(y1 - y0) : 0; }
};

struct RegionStats {
  size_t pixels = 0;       // in the region
  size_t finite = 0;       // of those, with a value (not NaN)
  double mean = 0;         // of the finite values
  double sigma = 0;        // their sample standard deviation (n - 1); 0 for fewer than two
  double valid_share = 0;  // of the region's pixels: valid == 1 where `valid` is given, else finite
};

// The statistics of a one-component image's region; `valid` (the frame's valid channel, same
// size) may be null.
RegionStats region_stats(const ImageValues& image, const uint8_t* valid, const PixelRect& region);

struct Histogram {
  std::vector<float> counts;    // finite values in each of the equal bins over [low, high]
  size_t below = 0, above = 0;  // finite values outside the range
};

// The histogram of a region's finite values; a value equal to `high` is in the last bin.
Histogram region_histogram(const ImageValues& image, const PixelRect& region, ValueRange range, int bins);

}  // namespace tof
