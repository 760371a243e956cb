// The lens model against OpenCV's forward model, written out here independently.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "test_util.h"
#include "tof/render/lens.h"
#include "tof/render/camera_rays.h"
#include "tof/render/pixel_samples.h"
#include "tof/render/renderer.h"

using namespace tof;

namespace {

// OpenCV's projection of undistorted normalised (x, y) to pixels (cv::projectPoints with
// the k1, k2, p1, p2, k3 model).
Eigen::Vector2d opencv_project(const Intrinsics& k, double x, double y) {
  const double k1 = k.distortion[0], k2 = k.distortion[1], p1 = k.distortion[2], p2 = k.distortion[3],
               k3 = k.distortion[4];
  const double r2 = x * x + y * y, r4 = r2 * r2, r6 = r4 * r2;
  const double radial = 1 + k1 * r2 + k2 * r4 + k3 * r6;
  const double xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x);
  const double yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y;
  return {k.fx * xd + k.cx, k.fy * yd + k.cy};
}

// OpenCV's rational model (cv::projectPoints with 8 coefficients: k1 k2 p1 p2 k3 k4 k5 k6).
Eigen::Vector2d opencv_rational_project(const Intrinsics& k, double x, double y) {
  const auto& d = k.distortion;
  const double r2 = x * x + y * y, r4 = r2 * r2, r6 = r4 * r2;
  const double radial = (1 + d[0] * r2 + d[1] * r4 + d[4] * r6) / (1 + d[5] * r2 + d[6] * r4 + d[7] * r6);
  const double xd = x * radial + 2 * d[2] * x * y + d[3] * (r2 + 2 * x * x);
  const double yd = y * radial + d[2] * (r2 + 2 * y * y) + 2 * d[3] * x * y;
  return {k.fx * xd + k.cx, k.fy * yd + k.cy};
}

// OpenCV's fisheye (cv::fisheye::projectPoints, no skew): theta = atan(r),
// theta_d = theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8), x_d = (theta_d / r) x.
Eigen::Vector2d opencv_fisheye_project(const Intrinsics& k, double x, double y) {
  const auto& d = k.distortion;
  const double r = std::hypot(x, y), theta = std::atan(r);
  const double t2 = theta * theta, t4 = t2 * t2, t6 = t4 * t2, t8 = t4 * t4;
  const double theta_d = theta * (1 + d[0] * t2 + d[1] * t4 + d[2] * t6 + d[3] * t8);
  const double scale = r > 1e-8 ? theta_d / r : 1.0;
  return {k.fx * scale * x + k.cx, k.fy * scale * y + k.cy};
}

Intrinsics strong_barrel() {
  Intrinsics k;
  k.width = 320;
  k.height = 240;
  k.fx = 250;
  k.fy = 245;
  k.cx = 161.3;
  k.cy = 118.7;
  k.distortion = {-0.32, 0.11, 0.0012, -0.0021, -0.015};
  return k;
}

}  // namespace

TEST(Lens, RayTableReprojectsBelowAMicroPixel) {
  const Intrinsics k = strong_barrel();
  Lens lens(k, LensOptions{});
  ASSERT_TRUE(lens.distorted());
  double worst = 0;
  for (int v = 0; v < k.height; ++v)
    for (int u = 0; u < k.width; ++u) {
      Eigen::Vector2d xy = lens.undistort_pixel(u, v);
      Eigen::Vector2d uv = opencv_project(k, xy.x(), xy.y());
      worst = std::max(worst, (uv - Eigen::Vector2d(u, v)).norm());
    }
  EXPECT_LT(worst, 1e-6);
  // Between pixel centres too (where spatial samples land).
  for (double u : {-0.4, 10.25, 160.5, 319.45})
    for (double v : {-0.45, 0.3, 119.9, 239.4}) {
      Eigen::Vector2d xy = lens.undistort(u, v);
      EXPECT_LT((opencv_project(k, xy.x(), xy.y()) - Eigen::Vector2d(u, v)).norm(), 1e-6) << u << "," << v;
    }
}

TEST(Lens, FivePointIterationWouldNotBeEnough) {
  // cv::undistortPoints' default: 5 fixed-point steps x = (x_d - tangential) / radial. At the
  // corner of this lens that leaves an error far above the table's; the table must not be it.
  const Intrinsics k = strong_barrel();
  const double xd = (0 - k.cx) / k.fx, yd = (0 - k.cy) / k.fy;
  double x = xd, y = yd;
  for (int i = 0; i < 5; ++i) {
    const double r2 = x * x + y * y;
    const double radial = 1 + k.distortion[0] * r2 + k.distortion[1] * r2 * r2 + k.distortion[4] * r2 * r2 * r2;
    const double dx = 2 * k.distortion[2] * x * y + k.distortion[3] * (r2 + 2 * x * x);
    const double dy = k.distortion[2] * (r2 + 2 * y * y) + 2 * k.distortion[3] * x * y;
    x = (xd - dx) / radial;
    y = (yd - dy) / radial;
  }
  const double opencv_error = (opencv_project(k, x, y) - Eigen::Vector2d(0, 0)).norm();
  Lens lens(k, LensOptions{});
  Eigen::Vector2d xy = lens.undistort_pixel(0, 0);
  const double table_error = (opencv_project(k, xy.x(), xy.y()) - Eigen::Vector2d(0, 0)).norm();
  EXPECT_GT(opencv_error, 1e-3);
  EXPECT_LT(table_error, 1e-6);
}

// The ray table of a lens model against the independent forward model, at every pixel centre
// and between them.
template <class Project>
void expect_inverts(const Intrinsics& k, Project project) {
  Lens lens(k, LensOptions{});
  ASSERT_TRUE(lens.distorted());
  double worst = 0;
  for (int v = 0; v < k.height; ++v)
    for (int u = 0; u < k.width; ++u) {
      const Eigen::Vector2d xy = lens.undistort_pixel(u, v);
      worst = std::max(worst, (project(k, xy.x(), xy.y()) - Eigen::Vector2d(u, v)).norm());
    }
  EXPECT_LT(worst, 1e-6);
  for (double u : {-0.4, 10.25, 160.5, 319.45})
    for (double v : {-0.45, 0.3, 119.9, 239.4}) {
      const Eigen::Vector2d xy = lens.undistort(u, v);
      EXPECT_LT((project(k, xy.x(), xy.y()) - Eigen::Vector2d(u, v)).norm(), 1e-6) << u << "," << v;
    }
}

TEST(Lens, RationalModelInvertsBelowAMicroPixel) {
  // A wide lens of the kind an Azure Kinect factory calibration describes: the rational
  // model's denominator does much of the radial work.
  Intrinsics k = strong_barrel();
  k.distortion = {0.6, 0.05, 0.0004, -0.0007, 0.0, 0.9, 0.15, 0.0};  // the corner at 0.66 of the pinhole's r
  expect_inverts(k, opencv_rational_project);
  // With k4 = k5 = k6 = 0 it is the 5-coefficient model.
  Intrinsics five = strong_barrel(), eight = strong_barrel();
  eight.distortion.resize(8, 0.0);
  const Lens a(five, LensOptions{}), b(eight, LensOptions{});
  EXPECT_EQ(a.undistort_pixel(3, 7), b.undistort_pixel(3, 7));
  EXPECT_EQ(a.area_scale(0.3, -0.2), b.area_scale(0.3, -0.2));
}

TEST(Lens, FisheyeInvertsBelowAMicroPixel) {
  Intrinsics k = strong_barrel();
  k.fx = k.fy = 140;  // the corner 56 degrees off the axis
  k.distortion_model = DistortionModel::fisheye;
  k.distortion = {0.08, -0.02, 0.004, -0.0005};
  expect_inverts(k, opencv_fisheye_project);
  // A pixel's area scale is the Jacobian's, numerically: (area on z = 1) / (pixel area / (fx fy)).
  const Lens lens(k, LensOptions{});
  const double h = 1e-4;
  for (auto [u, v] : {std::pair{0.0, 0.0}, {200.0, 50.0}, {161.3, 118.7}}) {
    const Eigen::Vector2d a = lens.undistort(u, v), b = lens.undistort(u + h, v), c = lens.undistort(u, v + h);
    const double area = std::abs((b - a).x() * (c - a).y() - (b - a).y() * (c - a).x()) * k.fx * k.fy / (h * h);
    EXPECT_NEAR(lens.area_scale(a.x(), a.y()), area, 1e-4 * area) << u << "," << v;
  }
}

TEST(Lens, FisheyeBeyondNinetyDegreesIsRefused) {
  Intrinsics k = strong_barrel();
  k.fx = k.fy = 80;  // the corner 114 degrees off the axis
  k.distortion_model = DistortionModel::fisheye;
  k.distortion = {0, 0, 0, 0};
  EXPECT_THAT(test::input_error_of([&] { Lens(k, LensOptions{}); }), ::testing::HasSubstr("90 degrees or more"));
}

TEST(Lens, FoldingDistortionIsRefused) {
  Intrinsics k = strong_barrel();
  k.distortion = {-2.0, 0, 0, 0, 0};  // r (1 - 2 r^2) turns back at r = 0.41, inside the image
  EXPECT_THAT(test::input_error_of([&] { Lens(k, LensOptions{}); }), ::testing::HasSubstr("cannot be inverted"));
}

TEST(SamplePattern, CentreAndStrata) {
  SamplingDesc sampling;
  SensorDesc sensor;
  SamplePattern one = SamplePattern::from_scene(sampling, sensor);
  ASSERT_EQ(one.count(), 1);
  EXPECT_EQ(one[0].du, 0.0);
  EXPECT_EQ(one[0].dv, 0.0);
  EXPECT_EQ(one[0].weight, 1.0);
  EXPECT_EQ(one[0].lens, Eigen::Vector2d(0, 0));

  sampling.spatial = 3;
  sensor.fill_factor = 0.25;  // sensitive area: the central half of the pixel's side
  SamplePattern nine = SamplePattern::from_scene(sampling, sensor);
  ASSERT_EQ(nine.count(), 9);
  double sum = 0;
  for (const auto& s : nine.samples()) {
    sum += s.weight;
    EXPECT_NEAR(s.weight, 1.0 / 9, 1e-12);
    EXPECT_LE(std::abs(s.du), 0.25);
    EXPECT_LE(std::abs(s.dv), 0.25);
  }
  EXPECT_NEAR(sum, 1.0, 1e-12);
  EXPECT_NEAR(nine[0].du, -1.0 / 3 * 0.5, 1e-12);  // stratum centres at (i + 0.5) / 3 - 0.5, times 0.5
  EXPECT_NEAR(nine[4].du, 0.0, 1e-12);
}

TEST(SamplePattern, GaussianAndMatrixWeights) {
  SamplingDesc sampling;
  SensorDesc sensor;
  sampling.spatial = 3;
  sampling.weights = SampleWeights::gaussian;
  sampling.gaussian_sigma_px = 0.4;
  SamplePattern g = SamplePattern::from_scene(sampling, sensor);
  // Side neighbour at 1/3 px, corner at sqrt(2)/3 px, relative to the centre.
  EXPECT_NEAR(g[1].weight / g[4].weight, std::exp(-(1.0 / 9) / (2 * 0.16)), 1e-12);
  EXPECT_NEAR(g[0].weight / g[4].weight, std::exp(-(2.0 / 9) / (2 * 0.16)), 1e-12);
  sampling.weights = SampleWeights::matrix;
  sampling.weight_matrix = {0, 1, 0, 1, 4, 1, 0, 1, 0};
  SamplePattern m = SamplePattern::from_scene(sampling, sensor);
  EXPECT_NEAR(m[4].weight, 0.5, 1e-12);
  EXPECT_NEAR(m[1].weight, 0.125, 1e-12);
  EXPECT_EQ(m[0].weight, 0.0);
}

TEST(SamplePattern, LensSamplesAreStratifiedOnTheAperture) {
  SamplingDesc sampling;
  SensorDesc sensor;
  sampling.spatial = 2;
  sampling.lens = 3;
  SamplePattern p = SamplePattern::from_scene(sampling, sensor);
  ASSERT_EQ(p.count(), 36);
  Eigen::Vector2d mean(0, 0);
  for (const auto& s : p.samples()) {
    EXPECT_LE(s.lens.norm(), 1.0 + 1e-12);
    mean += s.lens / 36.0;
    EXPECT_NEAR(s.weight, 1.0 / 36, 1e-12);
  }
  EXPECT_LT(mean.norm(), 1e-9);  // stratum centres of the concentric map are symmetric
  for (int i = 0; i < 36; ++i)
    for (int j = i + 1; j < 36; ++j) EXPECT_GT((p[i].lens - p[j].lens).norm(), 1e-6) << "two samples share a stratum";
}

// A tile's samples against their definition, sample by sample: pixel v W + u, the pattern's
// index and weight, the undistorted image-plane point of (u + du, v + dv) (the pixel centre's
// from the ray table), the area scale under distortion, and zeros in the padding, for a tile
// away from the image's corner, with one sample per pixel and with four.
TEST(TileSamples, EverySampleIsItsPixelsPatternPoint) {
  for (bool distorted : {false, true})
    for (int spatial : {1, 2}) {
      Intrinsics k = strong_barrel();
      if (!distorted) k.distortion = {0, 0, 0, 0, 0};
      const Lens lens(k, LensOptions{});
      ASSERT_EQ(lens.distorted(), distorted);
      SamplingDesc sampling;
      sampling.spatial = spatial;
      const SamplePattern pattern = SamplePattern::from_scene(sampling, SensorDesc{});
      const Tile tile{.x0 = 48, .y0 = 32, .x1 = 61, .y1 = 44};  // 13 x 12, not a multiple of 16
      const int per_pixel = pattern.count(), count = tile.pixel_count() * per_pixel;
      const size_t padded = size_t(count + 16);
      std::vector<int32_t> pixel(padded, 7);
      std::vector<uint16_t> sample(padded, 7);
      std::vector<float> weight(padded, 7.0f);
      TileSamples out;
      tile_samples(lens, pattern, tile, padded, pixel.data(), sample.data(), weight.data(), out);
      ASSERT_EQ(out.x.size(), padded);
      ASSERT_EQ(out.y.size(), padded);
      ASSERT_EQ(out.area_scale.size(), distorted ? padded : 0u);
      size_t i = 0;
      for (int v = tile.y0; v < tile.y1; ++v)
        for (int u = tile.x0; u < tile.x1; ++u)
          for (int s = 0; s < per_pixel; ++s, ++i) {
            SCOPED_TRACE(testing::Message() << "distorted " << distorted << " spatial " << spatial << " u " << u
                                            << " v " << v << " s " << s);
            const PixelSample& ps = pattern[s];
            EXPECT_EQ(pixel[i], v * k.width + u);
            EXPECT_EQ(sample[i], s);
            EXPECT_EQ(weight[i], float(ps.weight));
            const Eigen::Vector2d xy = !distorted
                                           ? Eigen::Vector2d((u + ps.du - k.cx) / k.fx, (v + ps.dv - k.cy) / k.fy)
                                       : ps.du == 0 && ps.dv == 0 ? lens.undistort_pixel(u, v)
                                                                  : lens.undistort(u + ps.du, v + ps.dv);
            EXPECT_EQ(out.x[i], float(xy.x()));
            EXPECT_EQ(out.y[i], float(xy.y()));
            if (distorted) {
              EXPECT_EQ(out.area_scale[i], float(lens.area_scale(xy.x(), xy.y())));
            }
          }
      for (; i < padded; ++i) {
        EXPECT_EQ(pixel[i], 0);
        EXPECT_EQ(sample[i], 0);
        EXPECT_EQ(weight[i], 0.0f);
        EXPECT_EQ(out.x[i], 0.0f);
        EXPECT_EQ(out.y[i], 0.0f);
        if (distorted) {
          EXPECT_EQ(out.area_scale[i], 0.0f);
        }
      }
    }
}
