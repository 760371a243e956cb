// Light transport beyond the direct path, against independent expectations: a numerical
// integral of the one-bounce term in a Lambertian corner, the geometric series inside a
// closed sphere, the unfolded path of a mirror, and the transient's sums.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstring>
#include <string>
#include <vector>

#include "test_util.h"
#include "tof/core/constants.h"
#include "tof/render/indirect_filter.h"
#include "tof/scene/scene_desc.h"
#include "tof/simulator.h"

namespace tof {
namespace {

Frame render(const std::string& toml, int threads = 0) {
  std::optional<tbb::global_control> limit;
  if (threads > 0) limit.emplace(tbb::global_control::max_allowed_parallelism, threads);
  Simulator sim(parse_scene_text(toml, "multipath.toml"), 5);
  return sim.render(0);
}

float at(const Frame& f, const std::string& channel, int u, int v) {
  const Channel& c = f.channels.at(channel);
  return c.data<float>()[size_t(v) * c.width + u];
}

// A 5x5 camera whose centre pixel (2, 2) looks along -z; no noise, light at the lens.
std::string camera(double x, double z, const std::string& sampling) {
  return "format = 1\n[sensor]\nresolution = [5, 5]\nfx = 100.0\nfy = 100.0\ncx = 2.0\ncy = 2.0\nnoise = false\n"
         "[sampling]\n" +
         sampling + "\n[camera]\nposition = [" + std::to_string(x) + ", 0.0, " + std::to_string(z) + "]\nlook_at = [" +
         std::to_string(x) + ", 0.0, " + std::to_string(z - 1) + "]\n";
}

std::string plane(const std::string& name, double w, double h, const std::string& position, double angle_deg,
                  double rho, const std::string& extra = "") {
  return "[[object]]\nname = \"" + name + "\"\nshape = \"plane\"\nsize = [" + std::to_string(w) + ", " +
         std::to_string(h) + "]\nposition = " + position +
         "\norientation = { axis = [0.0, 1.0, 0.0], angle_deg = " + std::to_string(angle_deg) + " }\n" +
         (rho >= 0 ? "nir_reflectivity = " + std::to_string(rho) + "\n" : "") + extra;
}

// The inside corner of a back wall (z = 0, x < 0) and a side wall (x = 0, z > 0), both 4 x 4 m.
std::string corner(double x, double rho_side, const std::string& sampling) {
  return camera(x, 2.0, sampling) + plane("back", 4, 4, "[-2.0, 0.0, 0.0]", 0, 0.8) +
         plane("side", 4, 4, "[0.0, 0.0, 2.0]", 90, rho_side);
}

constexpr double kFrequency = 20e6;

// The measured distance of a phasor sum of paths (length, weight).
double distance_of(std::complex<double> phasor) {
  double phase = std::arg(phasor);
  if (phase < 0) phase += 2 * M_PI;
  return phase / (2 * M_PI) * kSpeedOfLight_m_s / (2 * kFrequency);
}

std::complex<double> phasor(double path_m, double weight) {
  return std::polar(weight, 2 * M_PI * kFrequency * path_m / kSpeedOfLight_m_s);
}

struct CornerExpectation {
  double distance_m;       // measured distance with the one-bounce light
  double intensity_ratio;  // (direct + one bounce) / direct
};

// The one-bounce radiance at the back-wall point p = (x, 0, 0) from the side wall, by the
// midpoint rule over the side wall, with the light and the camera at C = (x, 0, 2):
// L1 = (rho/pi) int (rho/pi) E(q) cos_p cos_q / |p - q|^2 dA_q, E(q) = I cos_qL / |q - C|^2,
// each element at its own path length |C - q| + |q - p| + |p - C|.
CornerExpectation corner_expectation(double x, double rho_back, double rho_side) {
  const double intensity = 1.0 / (4 * M_PI);
  const Eigen::Vector3d c(x, 0, 2), p(x, 0, 0);
  const double direct = rho_back / M_PI * intensity / 4.0;  // cos = 1 at 2 m
  std::complex<double> sum = phasor(4.0, direct);
  double bounce = 0;
  const int n = 1000;
  const double cell = 4.0 / n;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const Eigen::Vector3d q(0.0, -2.0 + (i + 0.5) * cell, (j + 0.5) * cell);
      const Eigen::Vector3d to_c = c - q, to_p = p - q;
      const double dc = to_c.norm(), dp = to_p.norm();
      const double irradiance = intensity * (-x / dc) / (dc * dc);  // side wall normal -x, towards the room
      const double cos_q = -x / dp, cos_p = q.z() / dp;             // back wall normal +z
      const double radiance =
          rho_back / M_PI * (rho_side / M_PI * irradiance) * cos_p * cos_q / (dp * dp) * cell * cell;
      bounce += radiance;
      sum += phasor(dc + dp + 2.0, radiance);
    }
  return {distance_of(sum), (direct + bounce) / direct};
}

TEST(Multipath, LambertianCornerMatchesTheOneBounceIntegral) {
  for (double x : {-0.5, -0.2}) {
    const CornerExpectation expected = corner_expectation(x, 0.8, 0.8);
    const Frame direct = render(corner(x, 0.8, "bounces = 0"));
    const Frame multipath = render(corner(x, 0.8, "bounces = 1\nindirect_samples = 16384"));
    const double truth = at(direct, "gt_distance", 2, 2);
    ASSERT_NEAR(truth, 2.0, 1e-5);
    EXPECT_NEAR(at(direct, "distance", 2, 2), 2.0, 1e-4) << "direct light alone measures the truth";
    const double error_mm = (at(multipath, "distance", 2, 2) - truth) * 1e3;
    const double expected_mm = (expected.distance_m - 2.0) * 1e3;
    EXPECT_GT(expected_mm, 10.0) << "the corner pulls the distance away";
    EXPECT_NEAR(error_mm, expected_mm, 0.02 * expected_mm + 0.3) << "point " << -x << " m from the corner";
    const double ratio = at(multipath, "intensity", 2, 2) / at(direct, "intensity", 2, 2);
    EXPECT_NEAR(ratio, expected.intensity_ratio, 0.02 * (expected.intensity_ratio - 1) + 1e-3);
    std::printf("corner, %.1f m from it: distance error %.2f mm (integral %.2f mm), intensity x%.4f (integral x%.4f)\n",
                -x, error_mm, expected_mm, ratio, expected.intensity_ratio);
  }
}

TEST(Multipath, PathLengthsDoNotDependOnWhereTheSceneSits) {
  // The corner, camera and light moved together by 1000 m: the same paths (the same random
  // numbers), so the same distances up to float rounding at 1000 m. A continuation ray that
  // starts off the surface by a fraction of the coordinates and adds its own length made every
  // segment short by that offset: 5.9 mm (median) in this test before.
  auto moved = [](double shift_m, const std::string& sampling) {
    return fmt::format(
               "format = 1\n[sensor]\nresolution = [9, 9]\nfx = 20.0\nfy = 20.0\nnoise = false\n[sampling]\n{}\n"
               "[camera]\nposition = [{:f}, 0.0, 2.0]\nlook_at = [{:f}, 0.0, 1.0]\n",
               sampling, shift_m - 0.5, shift_m - 0.5) +
           plane("back", 4, 4, fmt::format("[{:f}, 0.0, 0.0]", shift_m - 2.0), 0, 0.8) +
           plane("side", 4, 4, fmt::format("[{:f}, 0.0, 2.0]", shift_m), 90, 0.8);
  };
  const std::string sampling = "bounces = 1\nindirect_samples = 256";
  const Frame here = render(moved(0.0, sampling)), far = render(moved(1000.0, sampling));
  const Frame direct = render(moved(0.0, "bounces = 0"));
  std::vector<double> differences, shifts;
  for (int v = 0; v < 9; ++v)
    for (int u = 0; u < 9; ++u) {
      if (at(here, "gt_distance", u, v) <= 0) continue;
      differences.push_back(std::abs(at(far, "distance", u, v) - at(here, "distance", u, v)));
      shifts.push_back(at(here, "distance", u, v) - at(direct, "distance", u, v));
    }
  ASSERT_GT(differences.size(), 60u);
  std::sort(differences.begin(), differences.end());
  std::sort(shifts.begin(), shifts.end());
  const double median_mm = differences[differences.size() / 2] * 1e3;
  std::printf("moved by 1000 m: median |difference| %.3f mm, largest %.3f mm (multipath shift median %.1f mm)\n",
              median_mm, differences.back() * 1e3, shifts[shifts.size() / 2] * 1e3);
  EXPECT_LT(median_mm, 0.5);
  EXPECT_GT(shifts[shifts.size() / 2], 0.005) << "the corner's multipath is there to compare";
}

// The filtered estimator against the path tracer on the corner seen by a 48x48 camera: its
// noise (two seeds) is several times lower for the same paths, its mean over the back wall
// agrees with a path-traced reference of many paths, it is deterministic for any thread
// count, and with enough paths it is the path tracer.
std::string wide_corner(const std::string& sampling) {
  return "format = 1\n[sensor]\nresolution = [48, 48]\nfov_deg = 60.0\nnoise = false\n[sampling]\n" + sampling +
         "\n[camera]\nposition = [-0.6, 0.0, 2.0]\nlook_at = [-0.6, 0.0, 1.0]\n" +
         plane("back", 4, 4, "[-2.0, 0.0, 0.0]", 0, 0.8) + plane("side", 4, 4, "[0.0, 0.0, 2.0]", 90, 0.8);
}

Frame render_seed(const std::string& toml, uint64_t seed) {
  Simulator sim(parse_scene_text(toml, "multipath.toml"), seed);
  return sim.render(0);
}

TEST(Multipath, TheFilteredEstimatorHasLessNoiseAndTheSameAnswer) {
  auto sampling = [](const char* estimator, int paths, int bounces = 1) {
    return fmt::format("bounces = {}\nindirect_samples = {}\nindirect_estimator = \"{}\"", bounces, paths, estimator);
  };
  const Frame direct = render_seed(wide_corner("bounces = 0"), 9);
  for (int bounces : {1, 2}) {
    const Frame reference = render_seed(wide_corner(sampling("path_traced", 1024, bounces)), 9);
    double noise[2] = {0, 0}, mean_error[2] = {0, 0}, worst_block[2] = {0, 0}, mean_shift = 0;
    int n = 0;
    for (int k = 0; k < 2; ++k) {
      const char* estimator = k == 0 ? "path_traced" : "filtered";
      const Frame a = render_seed(wide_corner(sampling(estimator, 16, bounces)), 1);
      const Frame b = render_seed(wide_corner(sampling(estimator, 16, bounces)), 2);
      n = 0;
      auto on_back_wall = [&](int u, int v) { return a.channels.at("object_id").data<int32_t>()[v * 48 + u] == 0; };
      for (int v = 0; v < 48; ++v)
        for (int u = 0; u < 48; ++u) {
          if (!on_back_wall(u, v)) continue;
          noise[k] += std::abs(at(a, "distance", u, v) - at(b, "distance", u, v)) / std::sqrt(2.0);
          mean_error[k] += at(a, "distance", u, v) - at(reference, "distance", u, v);
          mean_shift += at(reference, "distance", u, v) - at(direct, "distance", u, v);
          ++n;
        }
      noise[k] /= n, mean_error[k] /= n;
      // The largest error of an 8 x 8 block's mean on the back wall, edges and corner included.
      for (int y = 0; y < 48; y += 8)
        for (int x = 0; x < 48; x += 8) {
          double sum = 0;
          int count = 0;
          for (int v = y; v < y + 8; ++v)
            for (int u = x; u < x + 8; ++u)
              if (on_back_wall(u, v)) sum += at(a, "distance", u, v) - at(reference, "distance", u, v), ++count;
          if (count == 64) worst_block[k] = std::max(worst_block[k], std::abs(sum / count));
        }
    }
    mean_shift /= 2 * n;
    ASSERT_GT(n, 500);
    std::printf(
        "corner, %d bounce(s), 16 paths: noise %.2f mm path_traced, %.2f mm filtered; mean error %.2f / %.2f mm, "
        "worst 8x8 block %.2f / %.2f mm of a %.1f mm multipath shift\n",
        bounces, noise[0] * 1e3, noise[1] * 1e3, mean_error[0] * 1e3, mean_error[1] * 1e3, worst_block[0] * 1e3,
        worst_block[1] * 1e3, mean_shift * 1e3);
    EXPECT_LT(noise[1], noise[0] / 4) << bounces << " bounce(s)";
    // Some bias where the multipath curves fastest (the corner): a few percent of the shift.
    EXPECT_LT(std::abs(mean_error[1]), 0.03 * mean_shift) << bounces << " bounce(s)";
    // The worst block is at a corner of the image, where the window holds a quarter of its
    // samples and the quadratic fit has most of its noise (over three seeds 5-26 mm at one
    // bounce, about 11 % of the shift on average); elsewhere the blocks are within 10 mm.
    EXPECT_LT(worst_block[1], 0.3 * mean_shift) << bounces << " bounce(s)";
  }
  // Deterministic, whatever the threads.
  const std::string filtered = wide_corner(sampling("filtered", 16));
  const Frame one = render(filtered, 1), two = render(filtered, 2);
  for (const auto& [name, channel] : one.channels)
    EXPECT_EQ(0, std::memcmp(channel.bytes.data(), two.channels.at(name).bytes.data(), channel.bytes.size())) << name;
  // With many paths there is nothing left to smooth: the path tracer's bytes.
  EXPECT_EQ(indirect_filter_for(29000).sigma_px, 0.0);
  EXPECT_GT(indirect_filter_for(28000).sigma_px, 0.0);
  auto small = [&](const char* estimator) {
    std::string text = wide_corner(sampling(estimator, 29000));
    text.replace(text.find("[48, 48]"), 8, "[6, 6]");
    return render(text);
  };
  const Frame many = small("filtered"), plain = small("path_traced");
  EXPECT_EQ(0, std::memcmp(many.channels.at("distance").bytes.data(), plain.channels.at("distance").bytes.data(),
                           plain.channels.at("distance").bytes.size()));
}

TEST(Multipath, ABlackWallAddsNothingHoweverManyBounces) {
  const Frame direct = render(corner(-0.5, 0.0, "bounces = 0"));
  const Frame multipath = render(corner(-0.5, 0.0, "bounces = 4\nindirect_samples = 64"));
  for (const char* name : {"phase_0", "phase_1", "phase_2", "phase_3", "intensity", "distance"}) {
    const Channel &a = direct.channels.at(name), &b = multipath.channels.at(name);
    EXPECT_EQ(0, std::memcmp(a.bytes.data(), b.bytes.data(), a.bytes.size())) << name;
  }
}

TEST(Multipath, BouncesZeroIsTheSceneWithoutTheKey) {
  const std::string scene = corner(-0.5, 0.8, "spatial = 2");
  const Frame without = render(scene);
  const Frame with = render(corner(-0.5, 0.8, "spatial = 2\nbounces = 0\nindirect_samples = 8"));
  ASSERT_EQ(without.channels.size(), with.channels.size());
  for (const auto& [name, channel] : without.channels)
    EXPECT_EQ(0, std::memcmp(channel.bytes.data(), with.channels.at(name).bytes.data(), channel.bytes.size())) << name;
}

// Without indirect_samples a frame traces the estimator's default paths (scene_keys.h): the
// bytes of the same scene with 24 paths for one bounce, 48 for two, 16 for the path tracer,
// and not those of the other counts.
TEST(Multipath, WithoutIndirectSamplesAFrameTracesTheEstimatorsDefault) {
  auto same = [](const Frame& a, const Frame& b) {
    const Channel& x = a.channels.at("distance");
    const Channel& y = b.channels.at("distance");
    return x.bytes.size() == y.bytes.size() && std::memcmp(x.bytes.data(), y.bytes.data(), x.bytes.size()) == 0;
  };
  for (const auto& [sampling, paths] : std::vector<std::pair<std::string, int>>{
           {"bounces = 1", 24}, {"bounces = 2", 48}, {"bounces = 1\nindirect_estimator = \"path_traced\"", 16}}) {
    const Frame by_default = render(corner(-0.5, 0.8, sampling));
    EXPECT_TRUE(same(by_default, render(corner(-0.5, 0.8, sampling + fmt::format("\nindirect_samples = {}", paths)))))
        << sampling;
    EXPECT_FALSE(same(by_default, render(corner(-0.5, 0.8, sampling + "\nindirect_samples = 20")))) << sampling;
  }
}

// Inside a closed sphere with the light and camera at its centre, every point receives the
// same direct irradiance and sees the whole sphere: each bounce multiplies the radiance by
// rho, so k bounces give the intensity 1 + rho + ... + rho^k times the direct one.
TEST(Multipath, FurnaceSphereGivesTheGeometricSeries) {
  for (double rho : {0.5, 0.8}) {
    auto scene = [&](int bounces) {
      return camera(0.0, 0.0, "bounces = " + std::to_string(bounces) + "\nindirect_samples = 256") +
             "[[object]]\nname = \"sphere\"\nshape = \"sphere\"\nradius = 2.0\nnir_reflectivity = " +
             std::to_string(rho) + "\n";
    };
    const double direct = at(render(scene(0)), "intensity", 2, 2);
    double series = 1, term = 1;
    for (int bounces = 1; bounces <= 3; ++bounces) {
      term *= rho;
      series += term;
      const double ratio = at(render(scene(bounces)), "intensity", 2, 2) / direct;
      EXPECT_NEAR(ratio, series, 0.015 * series) << "rho " << rho << ", " << bounces << " bounces";
    }
  }
}

// The camera looks at a mirror 1 m ahead; a wall 1 m behind the camera faces it. The light
// at the lens lights the wall directly (1 m), the wall is seen in the mirror (2 m + 1 m):
// the pixel measures the unfolded path, 4 m, as 2 m. With two bounces the light also reaches
// the wall by way of the mirror (its image source 3 m away), at path 3 + 2 + 1 m.
TEST(Multipath, AMirrorShowsTheUnfoldedPath) {
  auto scene = [&](int bounces) {
    return camera(0.0, 0.0, "bounces = " + std::to_string(bounces) + "\nindirect_samples = 16") +
           plane("mirror", 10, 10, "[0.0, 0.0, -1.0]", 0, -1, "material = \"mirror\"\n") +
           plane("wall", 10, 10, "[0.0, 0.0, 1.0]", 180, 0.6);
  };
  const Frame none = render(scene(0));
  EXPECT_EQ(at(none, "intensity", 2, 2), 0.0f) << "without reflections a mirror sends no light of its own";
  const Frame one = render(scene(1));
  EXPECT_NEAR(at(one, "distance", 2, 2), 2.0, 1e-4);
  EXPECT_NEAR(at(one, "gt_distance", 2, 2), 1.0, 1e-5) << "the ground truth is the mirror's surface";
  // Intensity: the wall's radiance rho I / (pi 1^2) seen through the mirror's F0 = 0.9, against
  // the same wall seen directly at 1 m (nothing else changes at the centre pixel).
  const Frame wall = render(camera(0.0, 0.0, "") + plane("wall", 10, 10, "[0.0, 0.0, -1.0]", 0, 0.6));
  EXPECT_NEAR(at(one, "intensity", 2, 2) / at(wall, "intensity", 2, 2), 0.9, 1e-4);
  const Frame two = render(scene(2));
  const std::complex<double> sum = phasor(4.0, 1.0) + phasor(6.0, 0.9 / 9.0);
  EXPECT_NEAR(at(two, "intensity", 2, 2) / at(one, "intensity", 2, 2), 1.0 + 0.9 / 9.0, 1e-4);
  EXPECT_NEAR(at(two, "distance", 2, 2), distance_of(sum), 1e-4);
}

// The transient correlates to the taps it ships with, for the path tracer and for the filtered
// estimator (whose filter smooths the transient's sampled light with the taps' weights).
TEST(Multipath, TransientSumsToTheTapsAndStartsAtTheDirectPath) {
  const double bin_m = 0.01;
  auto scene = [&](const char* estimator) {
    return corner(-0.5, 0.8,
                  fmt::format("bounces = 2\nindirect_samples = 64\nindirect_estimator = \"{}\"", estimator)) +
           "[transient]\nbins = 1500\nbin_m = " + std::to_string(bin_m) + "\n";
  };
  const Frame path_traced = render(scene("path_traced"));
  const Frame filtered = render(scene("filtered"));
  ASSERT_TRUE(filtered.has("sampled_transient")) << "the filter's input, kept apart";
  // The filter changed the transient (it is not the path tracer's any more) ...
  const Channel &t_traced = path_traced.channels.at("transient"), &t_filtered = filtered.channels.at("transient");
  ASSERT_EQ(t_filtered.bytes.size(), t_traced.bytes.size());
  EXPECT_NE(0, std::memcmp(t_filtered.bytes.data(), t_traced.bytes.data(), t_traced.bytes.size()));
  for (const Frame* f : {&path_traced, &filtered}) {
    const Channel& t = f->channels.at("transient");
    ASSERT_EQ(t.components, 1500);
    const float* a = f->channels.at("tap_a_0").data<float>();
    const float* b = f->channels.at("tap_b_0").data<float>();
    for (int pixel = 0; pixel < 25; ++pixel) {
      const float* histogram = t.data<float>() + size_t(pixel) * 1500;
      double sum = 0, re_a_minus_b = 0;
      const double direct_path = 2 * f->channels.at("gt_distance").data<float>()[pixel];
      for (int k = 0; k < 1500; ++k) {
        sum += histogram[k];
        if ((k + 1) * bin_m < direct_path - 1e-4) {
          // (The filter's local fit may leave a few electrons of rounding in an empty bin.)
          EXPECT_LE(std::abs(histogram[k]), 1e-4f * float(a[pixel] + b[pixel])) << "light before the direct path";
        }
        // Correlated again at the bin's centre (exposure 0: phase offset 0; the default contrast 2 / pi).
        re_a_minus_b +=
            2 / M_PI * histogram[k] * std::cos(2 * M_PI * kFrequency * (k + 0.5) * bin_m / kSpeedOfLight_m_s);
      }
      EXPECT_NEAR(sum, a[pixel] + b[pixel], 1e-4 * (a[pixel] + b[pixel])) << (f == &filtered ? "filtered" : "");
      // Half a bin of path is at most 0.0047 rad at 20 MHz: the re-correlated difference is off
      // by at most that fraction of the tap sum.
      EXPECT_NEAR(re_a_minus_b, a[pixel] - b[pixel], 0.005 * (a[pixel] + b[pixel]))
          << (f == &filtered ? "filtered" : "");
    }
  }
}

// A glossy wall's highlight sits where the half vector between the camera and the light is the
// wall's normal: with the camera at the origin, the light 0.4 m to its right and the wall 2 m
// ahead, at x = 0.2 m, the pixel fx 0.2 / 2 right of the centre (direct light, bounces = 0).
TEST(Multipath, AGlossyWallsHighlightIsWhereTheMirrorDirectionMeetsTheLight) {
  auto scene = [](const std::string& material) {
    return std::string(
               "format = 1\n[sensor]\nresolution = [101, 11]\nfx = 200.0\nfy = 200.0\ncx = 50.0\n"
               "cy = 5.0\nnoise = false\n[[light]]\noffset = [0.4, 0.0, 0.0]\n") +
           plane("wall", 20, 20, "[0.0, 0.0, -2.0]", 0, 0.02, material);
  };
  const Frame glossy = render(scene("material = \"glossy\"\nspecular = 0.5\nroughness = 0.05\n"));
  const Frame diffuse = render(scene(""));
  auto brightest = [](const Frame& f) {
    int best = 0;
    for (int u = 0; u < 101; ++u)
      if (at(f, "intensity", u, 5) > at(f, "intensity", best, 5)) best = u;
    return best;
  };
  EXPECT_NEAR(brightest(glossy), 50 + 200 * 0.2 / 2, 1);
  EXPECT_GT(at(glossy, "intensity", 70, 5), 20 * at(glossy, "intensity", 30, 5)) << "a narrow lobe";
  // A Lambertian wall is brightest where the light's cos / r^2 = 2 / r^3 times the lens's
  // cos^4 = 16 / (x^2 + 4)^2 peaks: between the camera's axis and the light.
  int expected = 0;
  double best = 0;
  for (int u = 0; u < 101; ++u) {
    const double x = 2.0 * (u - 50) / 200.0, r = std::hypot(x - 0.4, 2.0);
    const double value = 2 / (r * r * r) * 16 / ((x * x + 4) * (x * x + 4));
    if (value > best) best = value, expected = u;
  }
  EXPECT_EQ(brightest(diffuse), expected);
}

// A narrow cone light lights only the back wall near the axis: the side wall, outside the
// cone, receives nothing and reflects nothing, so one bounce adds nothing; a wide cone that
// reaches the side wall does add light.
TEST(Multipath, ConeLightsEmitOnlyInsideTheirConeAlongEveryPath) {
  auto scene = [&](double cone_deg, int bounces) {
    return corner(-0.5, 0.8, "bounces = " + std::to_string(bounces) + "\nindirect_samples = 256") +
           "[[light]]\ncone_deg = " + std::to_string(cone_deg) + "\n";
  };
  const float narrow0 = at(render(scene(10, 0)), "intensity", 2, 2);
  EXPECT_EQ(at(render(scene(10, 1)), "intensity", 2, 2), narrow0);
  EXPECT_GT(at(render(scene(150, 1)), "intensity", 2, 2), 1.1f * at(render(scene(150, 0)), "intensity", 2, 2));
}

// material = "model": an OBJ whose MTL gives Ks 0.3 and Ns 98 is glossy with F0 0.3 and
// alpha sqrt(2 / 100), exactly as the same plane written with those keys; without the key
// the same file is diffuse.
TEST(Multipath, AModelFilesSpecularMaterialIsUsedWhenAskedFor) {
  test::TempDir dir;
  dir.write("shiny.mtl", "newmtl shiny\nKd 0.5 0.5 0.5\nKs 0.3 0.3 0.3\nNs 98\n");
  const std::string obj = dir.write("shiny.obj",
                                    "mtllib shiny.mtl\nv -2 -2 0\nv 2 -2 0\nv 2 2 0\nv -2 2 0\n"
                                    "usemtl shiny\nf 1 2 3\nf 1 3 4\n");
  auto scene = [&](const std::string& object) {
    return "format = 1\n[sensor]\nresolution = [9, 9]\nnoise = false\n[[light]]\noffset = [0.4, 0.0, 0.0]\n"
           "[[object]]\nname = \"board\"\nposition = [0.0, 0.0, -2.0]\n" +
           object;
  };
  const Frame model = render(scene("file = \"" + obj + "\"\nmaterial = \"model\"\n"));
  const Frame diffuse = render(scene("file = \"" + obj + "\"\n"));
  const Frame keys =
      render(scene("shape = \"plane\"\nmaterial = \"glossy\"\nnir_reflectivity = 0.5\n"
                   "specular = 0.3\nroughness = " +
                   std::to_string(std::sqrt(2.0 / 100.0)) + "\n"));
  int differ = 0;
  for (int v = 0; v < 9; ++v)
    for (int u = 0; u < 9; ++u) {
      const float m = at(model, "intensity", u, v), k = at(keys, "intensity", u, v), d = at(diffuse, "intensity", u, v);
      EXPECT_NEAR(m, k, 1e-5f * k) << u << ", " << v;
      differ += std::abs(m - d) > 1e-3f * d;
    }
  EXPECT_GT(differ, 40) << "glossy is not Lambertian";
}

TEST(Multipath, SameBytesForOneAndTwoThreads) {
  const std::string scene =
      corner(-0.5, 0.8, "bounces = 3\nindirect_samples = 16\nspatial = 2") + "[transient]\nbins = 64\nbin_m = 0.1\n";
  const Frame one = render(scene, 1), two = render(scene, 2);
  for (const auto& [name, channel] : one.channels)
    EXPECT_EQ(0, std::memcmp(channel.bytes.data(), two.channels.at(name).bytes.data(), channel.bytes.size())) << name;
}

TEST(Multipath, ExposuresOfAFrameShareTheirPaths) {
  // Every exposure traces the same paths: the tap sums of the four phase images (which do not
  // depend on the phase offset) agree to rounding, with few paths. The back wall has keys that
  // hold it still, so the scene counts as animated and each exposure is traced at its own
  // times (a static scene would share one trace and prove nothing about the random numbers).
  const std::string held =
      "keys = [ { time_s = 0.0, position = [-2.0, 0.0, 0.0] }, "
      "{ time_s = 1.0, position = [-2.0, 0.0, 0.0] } ]\n";
  const Frame f =
      render(camera(-0.5, 2.0, "bounces = 2\nindirect_samples = 2") +
             plane("back", 4, 4, "[-2.0, 0.0, 0.0]", 0, 0.8, held) + plane("side", 4, 4, "[0.0, 0.0, 2.0]", 90, 0.8));
  for (int pixel = 0; pixel < 25; ++pixel) {
    const double sum0 = f.channels.at("tap_a_0").data<float>()[pixel] + f.channels.at("tap_b_0").data<float>()[pixel];
    for (int i = 1; i < 4; ++i) {
      const std::string a = "tap_a_" + std::to_string(i), b = "tap_b_" + std::to_string(i);
      const double sum = f.channels.at(a).data<float>()[pixel] + f.channels.at(b).data<float>()[pixel];
      EXPECT_NEAR(sum, sum0, 1e-5 * sum0);
    }
  }
}

}  // namespace
}  // namespace tof
