// The numbers the viewer shows: its error images, percentile ranges, region statistics and
// histograms, against values worked out by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <numeric>

#include "../src/viewer/image_stats.h"
#include "../src/viewer/image_values.h"

namespace tof {
namespace {

ImageValues image_of(int width, int height, std::vector<float> values) {
  ImageValues v;
  v.width = width, v.height = height;
  v.values = std::move(values);
  return v;
}

TEST(ImageStats, PercentileRangesAreNearestRankOfTheFiniteValues) {
  std::vector<float> values(100);
  std::iota(values.begin(), values.end(), 1.0f);  // 1 .. 100
  values.push_back(NAN);
  values.push_back(INFINITY);
  values.push_back(NAN);
  values.push_back(NAN);
  const ImageValues image = image_of(8, 13, values);
  EXPECT_FLOAT_EQ(percentile_range(image, 1, 99, false).low, 1.0f);
  EXPECT_FLOAT_EQ(percentile_range(image, 1, 99, false).high, 99.0f);
  EXPECT_FLOAT_EQ(percentile_range(image, 5, 95, false).low, 5.0f);
  EXPECT_FLOAT_EQ(percentile_range(image, 5, 95, false).high, 95.0f);
  EXPECT_FLOAT_EQ(percentile_range(image, 0, 100, false).low, 1.0f);
  EXPECT_FLOAT_EQ(percentile_range(image, 0, 100, false).high, 100.0f);
  // One outlier does not stretch the range.
  std::vector<float> with_outlier(99, 2.0f);
  for (size_t i = 0; i < with_outlier.size(); ++i) with_outlier[i] = 2.0f + 0.01f * float(i);
  with_outlier.push_back(1e6f);
  EXPECT_LT(percentile_range(image_of(10, 10, with_outlier), 1, 99, false).high, 3.0f);
  // Symmetric (the diverging map): the larger end's magnitude on both sides.
  const ValueRange s = percentile_range(image_of(5, 1, {-3, -1, 0, 0.5f, 1}), 0, 100, true);
  EXPECT_FLOAT_EQ(s.low, -3.0f);
  EXPECT_FLOAT_EQ(s.high, 3.0f);
  // Nothing finite, or one value: a usable range.
  EXPECT_FLOAT_EQ(percentile_range(image_of(2, 1, {NAN, NAN}), 1, 99, false).high, 1.0f);
  const ValueRange flat = percentile_range(image_of(2, 1, {4, 4}), 1, 99, false);
  EXPECT_FLOAT_EQ(flat.low, 4.0f);
  EXPECT_FLOAT_EQ(flat.high, 5.0f);
}

TEST(ImageStats, RegionStatisticsAndValidShare) {
  // 4 x 3, row-major; the region is columns 1..2 of rows 0..1: 2, 3, 6, NaN.
  const ImageValues image = image_of(4, 3, {1, 2, 3, 4, 5, 6, NAN, 8, 9, 10, 11, 12});
  const PixelRect region = PixelRect::spanning(2, 1, 1, 0, 4, 3);  // corners in either order
  EXPECT_EQ(region.pixel_count(), 4u);
  const uint8_t valid[12] = {1, 1, 0, 1, 1, 1, 0, 1, 1, 1, 1, 1};
  const RegionStats s = region_stats(image, valid, region);
  EXPECT_EQ(s.pixels, 4u);
  EXPECT_EQ(s.finite, 3u);
  EXPECT_DOUBLE_EQ(s.mean, 11.0 / 3.0);
  // Sample variance of 2, 3, 6: ((5/3)^2 + (2/3)^2 + (7/3)^2) / 2 = 13/3.
  EXPECT_NEAR(s.sigma, std::sqrt(13.0 / 3.0), 1e-12);
  EXPECT_DOUBLE_EQ(s.valid_share, 2.0 / 4.0);                                     // pixels 1 and 5 valid, 2 and 6 not
  EXPECT_DOUBLE_EQ(region_stats(image, nullptr, region).valid_share, 3.0 / 4.0);  // without valid: finite
  // The whole image; a rectangle past the edges is clipped.
  EXPECT_EQ(region_stats(image, nullptr, PixelRect::spanning(-5, -5, 10, 10, 4, 3)).pixels, 12u);
}

TEST(ImageStats, HistogramBinsCountTheRegionsFiniteValues) {
  const ImageValues image = image_of(6, 2, {0, 1, 2, 3, 4, 5, 6, 7, 8, 10, -1, NAN});
  const Histogram h = region_histogram(image, {0, 0, 6, 2}, {0, 10}, 5);
  ASSERT_EQ(h.counts.size(), 5u);
  // [0,2): 0 1; [2,4): 2 3; [4,6): 4 5; [6,8): 6 7; [8,10]: 8 10 (the upper end is in the last bin).
  for (float c : h.counts) EXPECT_FLOAT_EQ(c, 2.0f);
  EXPECT_EQ(h.below, 1u);
  EXPECT_EQ(h.above, 0u);
  const Histogram narrow = region_histogram(image, {0, 0, 6, 2}, {2, 6}, 2);
  EXPECT_EQ(narrow.below, 3u);  // 0, 1, -1
  EXPECT_EQ(narrow.above, 3u);  // 7, 8, 10 (6, the upper end, is in the last bin)
  EXPECT_FLOAT_EQ(narrow.counts[0] + narrow.counts[1], 5.0f);
}

TEST(ImageStats, ErrorImagesMaskInvalidPixelsAndPixelsThatSeeNothing) {
  Frame frame;
  auto add = [&](const char* name, DType type) -> Channel& {
    return frame.channels.emplace(name, Channel(type, 3, 1)).first->second;
  };
  float* distance = add("distance", DType::f32).data<float>();
  float* truth = add("gt_distance", DType::f32).data<float>();
  uint8_t* valid = add("valid", DType::u8).data<uint8_t>();
  const float d[3] = {2.01f, 3.0f, 0.7f}, t[3] = {2.0f, 3.1f, 0.0f};
  const uint8_t ok[3] = {1, 0, 1};  // pixel 2 is "valid" (ambient light) but its ray hits nothing
  for (int i = 0; i < 3; ++i) distance[i] = d[i], truth[i] = t[i], valid[i] = ok[i];
  const ImageValues error = image_values(frame, "distance_error");
  EXPECT_FLOAT_EQ(error.values[0], 2.01f - 2.0f);
  EXPECT_TRUE(std::isnan(error.values[1]));
  EXPECT_TRUE(std::isnan(error.values[2]));
  EXPECT_EQ(error.unit, "m");
}

}  // namespace
}  // namespace tof
