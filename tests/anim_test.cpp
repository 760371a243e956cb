// Keyframe tracks and the acquisition schedule against closed forms.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "test_util.h"
#include "tof/scene/tracks.h"
#include "tof/anim/track.h"
#include "tof/sensor/schedule.h"
#include "tof/simulator.h"

using namespace tof;

namespace {

PoseKeyframe key(double t, Eigen::Vector3d p, double angle_deg = 0, Eigen::Vector3d axis = Eigen::Vector3d::UnitY()) {
  PoseKeyframe k;
  k.time_s = t;
  k.pose.position = p;
  k.pose.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(angle_deg * M_PI / 180, axis));
  return k;
}

double angle_about_y(const Eigen::Quaterniond& q) {
  Eigen::Vector3d x = q * Eigen::Vector3d::UnitX();
  return std::atan2(-x.z(), x.x()) * 180 / M_PI;
}

}  // namespace

TEST(Track, ReachesEveryKeyAtItsTime) {
  std::vector<PoseKeyframe> keys = {key(0.0, {0, 0, 0}, 0), key(0.3, {1, 2, 0}, 40), key(1.0, {-1, 0, 3}, 10),
                                    key(1.2, {0, 5, 1}, 80)};
  for (auto interpolation : {Interpolation::linear, Interpolation::catmull_rom})
    for (auto rotation : {RotationInterpolation::slerp, RotationInterpolation::squad}) {
      PoseTrack track(keys, interpolation, rotation, false);
      for (const auto& k : keys) {
        Pose p = track.at(k.time_s);
        EXPECT_LT((p.position - k.pose.position).norm(), 1e-12);
        EXPECT_LT(p.orientation.angularDistance(k.pose.orientation), 1e-9);
      }
      // Held before the first key and after the last.
      EXPECT_LT((track.at(-5.0).position - keys.front().pose.position).norm(), 1e-12);
      EXPECT_LT((track.at(9.0).position - keys.back().pose.position).norm(), 1e-12);
    }
}

TEST(Track, CatmullRomMidpointOfEvenKeys) {
  const Eigen::Vector3d p0(0, 0, 0), p1(1, 2, 0), p2(3, 1, 1), p3(4, 4, -2);
  PoseTrack track({key(0, p0), key(1, p1), key(2, p2), key(3, p3)}, Interpolation::catmull_rom,
                  RotationInterpolation::slerp, false);
  EXPECT_LT((track.at(1.5).position - (-p0 + 9 * p1 + 9 * p2 - p3) / 16).norm(), 1e-12);
  // Linear is the straight line.
  PoseTrack linear({key(0, p0), key(1, p1), key(2, p2), key(3, p3)}, Interpolation::linear,
                   RotationInterpolation::slerp, false);
  EXPECT_LT((linear.at(1.25).position - (0.75 * p1 + 0.25 * p2)).norm(), 1e-12);
}

TEST(Track, SlerpTurnsAtConstantAngularSpeed) {
  PoseTrack track({key(0, {0, 0, 0}, 0), key(2, {0, 0, 0}, 120)}, Interpolation::linear, RotationInterpolation::slerp,
                  false);
  for (double t = 0; t <= 2.0; t += 0.125) EXPECT_NEAR(angle_about_y(track.at(t).orientation), 60 * t, 1e-9);
  // The rotation stays about the key axis.
  Eigen::Vector3d axis = Eigen::AngleAxisd(track.at(0.7).orientation).axis();
  EXPECT_NEAR(std::abs(axis.y()), 1.0, 1e-12);
  // Squad on keys about one axis, evenly spaced and turning evenly, is the same motion.
  PoseTrack squad({key(0, {0, 0, 0}, 0), key(1, {0, 0, 0}, 30), key(2, {0, 0, 0}, 60), key(3, {0, 0, 0}, 90)},
                  Interpolation::linear, RotationInterpolation::squad, false);
  for (double t = 0; t <= 3.0; t += 0.1) EXPECT_NEAR(angle_about_y(squad.at(t).orientation), 30 * t, 1e-9);
}

TEST(Track, ShortestPathAndLoop) {
  // 170 degrees then -170 degrees: the short way is 20 degrees through 180.
  PoseTrack track({key(0, {0, 0, 0}, 170), key(1, {0, 0, 0}, -170)}, Interpolation::linear,
                  RotationInterpolation::slerp, false);
  EXPECT_NEAR(std::abs(angle_about_y(track.at(0.5).orientation)), 180.0, 1e-9);
  PoseTrack loop({key(1, {0, 0, 0}), key(3, {2, 0, 0})}, Interpolation::linear, RotationInterpolation::slerp, true);
  EXPECT_NEAR(loop.at(2.0).position.x(), 1.0, 1e-12);
  EXPECT_NEAR(loop.at(4.0).position.x(), 1.0, 1e-12);   // 4 = 2 + one period
  EXPECT_NEAR(loop.at(-0.5).position.x(), 0.5, 1e-12);  // before the first key, wrapped back
}

TEST(Track, SceneKeysFillWhatTheyLeaveOut) {
  SceneDesc s = parse_scene_text(R"(format = 1
[camera]
position = [0.0, 0.0, 0.0]
look_at = [0.0, 0.0, -5.0]
keys = [ { time_s = 0.0 }, { time_s = 1.0, position = [2.0, 0.0, 0.0] } ]
[[object]]
shape = "box"
position = [0.0, 1.0, -2.0]
scale = 2.0
keys = [ { time_s = 0.0 }, { time_s = 1.0, orientation = { axis = [0.0, 1.0, 0.0], angle_deg = 90.0 } } ]
)",
                                 "t.toml");
  PoseTrack object = object_track(s.objects[0]);
  Pose half = object.at(0.5);
  EXPECT_LT((half.position - Eigen::Vector3d(0, 1, -2)).norm(), 1e-12);  // position from the static value
  EXPECT_NEAR(half.scale.x(), 2.0, 1e-12);
  EXPECT_NEAR(angle_about_y(half.orientation), 45.0, 1e-9);
  // The camera moves and keeps looking at its static look_at point.
  PoseTrack camera = camera_track(s.camera);
  Pose end = camera.at(1.0);
  Eigen::Vector3d forward = end.orientation * Eigen::Vector3d(0, 0, -1);
  EXPECT_LT((forward - Eigen::Vector3d(-2, 0, -5).normalized()).norm(), 1e-9);
}

TEST(Schedule, PhaseImagesAndTemporalSamples) {
  SceneDesc s = parse_scene_text(R"(format = 1
[sensor]
phases = 4
frame_rate_hz = 50.0
exposure_time_s = 2e-3
readout_time_s = 1e-3
[sampling]
temporal = 4
[sequence]
start_time_s = 0.5
[[object]]
shape = "plane"
)",
                                 "s.toml");
  FrameTiming f = frame_timing(s, 3);
  EXPECT_DOUBLE_EQ(f.start_time_s, 0.5 + 3 / 50.0);
  ASSERT_EQ(f.exposures.size(), 4u);
  for (int i = 0; i < 4; ++i) {
    const Exposure& e = f.exposures[i];
    EXPECT_NEAR(e.start_time_s, f.start_time_s + i * 3e-3, 1e-15);
    EXPECT_DOUBLE_EQ(e.duration_s, 2e-3);
    EXPECT_NEAR(e.phase_offset_rad, i * M_PI / 2, 1e-15);
    ASSERT_EQ(e.sample_times_s.size(), 4u);
    for (int j = 0; j < 4; ++j) EXPECT_NEAR(e.sample_times_s[j], e.start_time_s + (j + 0.5) / 4 * 2e-3, 1e-15);
  }
  // Middle of the acquisition: first start to last end, 0 .. 3 * 3 ms + 2 ms.
  EXPECT_NEAR(f.gt_time_s, f.start_time_s + 5.5e-3, 1e-15);

  // Jittered samples stay inside their own strata, differ per frame, and repeat per seed.
  s.sampling.jitter = true;
  FrameTiming a = frame_timing(s, 3, 7), b = frame_timing(s, 3, 7), c = frame_timing(s, 4, 7);
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      const double start = a.exposures[i].start_time_s + j / 4.0 * 2e-3;
      EXPECT_GE(a.exposures[i].sample_times_s[j], start);
      EXPECT_LT(a.exposures[i].sample_times_s[j], start + 0.5e-3);
      EXPECT_EQ(a.exposures[i].sample_times_s[j], b.exposures[i].sample_times_s[j]);
      EXPECT_NE(a.exposures[i].sample_times_s[j] - a.start_time_s, c.exposures[i].sample_times_s[j] - c.start_time_s);
    }
}

TEST(Schedule, ExplicitExposuresAreData) {
  // A Kinect-v2-like schedule: 3 frequencies x 3 phases.
  std::string text = "format = 1\n[sensor]\nframe_rate_hz = 30.0\n[[object]]\nshape = \"plane\"\n";
  const double f[3] = {80e6, 16e6, 120e6};
  for (int k = 0; k < 3; ++k)
    for (int i = 0; i < 3; ++i)
      text += "[[exposure]]\nmodulation_frequency_hz = " + std::to_string(f[k]) +
              "\nphase_offset_deg = " + std::to_string(120 * i) +
              "\nstart_s = " + std::to_string((3 * k + i) * 1.5e-3) + "\nduration_s = 1e-3\n";
  SceneDesc s = parse_scene_text(text, "k.toml");
  FrameTiming t = frame_timing(s, 0);
  ASSERT_EQ(t.exposures.size(), 9u);
  EXPECT_DOUBLE_EQ(t.exposures[4].modulation_frequency_hz, 16e6);
  EXPECT_NEAR(t.exposures[4].phase_offset_rad, 2 * M_PI / 3, 1e-12);
  EXPECT_NEAR(t.exposures[8].start_time_s, 12e-3, 1e-15);

  using ::testing::HasSubstr;
  EXPECT_THAT(test::input_error_of([] {
                parse_scene_text(
                    "format = 1\n[[object]]\nshape = \"plane\"\n[[exposure]]\nstart_s = 0.0\n"
                    "duration_s = 2e-3\n[[exposure]]\nstart_s = 1e-3\n",
                    "o.toml");
              }),
              HasSubstr("exposure 1 starts at 0.001 s, before exposure 0 ends (0.002 s)"));
  EXPECT_THAT(test::input_error_of([] {
                parse_scene_text(
                    "format = 1\n[[object]]\nshape = \"plane\"\n[[exposure]]\nstart_s = 0.03\n"
                    "duration_s = 0.01\n",
                    "o.toml");
              }),
              HasSubstr("after the frame period"));
}

namespace {

// Weighted fraction of each pixel's samples (over all temporal samples) that hit object 0,
// for one exposure of frame 0.
std::vector<double> coverage(const Simulator& sim, int exposure) {
  const Intrinsics& k = sim.intrinsics();
  std::vector<double> c(size_t(k.width) * k.height, 0.0);
  const FrameTiming timing = sim.timing(0);
  const double per_time = 1.0 / timing.exposures[exposure].sample_times_s.size();
  sim.gather_exposure(timing, exposure, [&](const Tile&, const SampleBuffer& b, int) {
    for (int i = 0; i < b.count; ++i)
      if (b.object_id[i] == 0) c[size_t(b.pixel[i])] += b.weight[i] * per_time;  // tiles never overlap
  });
  return c;
}

double centroid_u(const std::vector<double>& c, int width) {
  double sum = 0, weighted = 0;
  for (size_t p = 0; p < c.size(); ++p) {
    sum += c[p];
    weighted += c[p] * double(p % width);
  }
  return weighted / sum;
}

// A plate moving right at 30 m/s, 3 m away; 4 phase images 5 ms apart.
std::string moving_plate(int temporal) {
  return R"(format = 1
[sensor]
resolution = [80, 20]
fx = 40.0
fy = 40.0
frame_rate_hz = 40.0
exposure_time_s = 4e-3
readout_time_s = 1e-3
[sampling]
temporal = )" +
         std::to_string(temporal) + R"(
[[object]]
name = "plate"
shape = "plane"
size = [0.5, 2.0]
position = [-0.5, 0.0, -3.0]
keys = [ { time_s = 0.0, position = [-0.5, 0.0, -3.0] }, { time_s = 1.0, position = [29.5, 0.0, -3.0] } ]
)";
}

}  // namespace

TEST(Motion, PlateMovesBetweenPhaseImages) {
  Simulator sim(parse_scene_text(moving_plate(1), "m.toml"));
  // Each phase image sees the plate at its own time: centroid moves by v dt fx / z pixels
  // per phase image = 30 * 5e-3 * 40 / 3 = 2 px.
  std::vector<double> centroids;
  for (int i = 0; i < 4; ++i) centroids.push_back(centroid_u(coverage(sim, i), 80));
  for (int i = 1; i < 4; ++i) EXPECT_NEAR(centroids[i] - centroids[i - 1], 2.0, 0.05);
}

TEST(Motion, TemporalSamplesBlurWithinAnExposure) {
  // During one 4 ms exposure the plate moves 30 * 4e-3 * 40 / 3 = 1.6 px: with one time
  // sample the edges are sharp (one partial pixel per edge at most); with eight they ramp.
  auto partial = [](const std::vector<double>& c) {
    int n = 0;
    for (int u = 0; u < 80; ++u) n += c[10 * 80 + u] > 0.01 && c[10 * 80 + u] < 0.99;
    return n;
  };
  Simulator sharp(parse_scene_text(moving_plate(1), "m.toml")), blurred(parse_scene_text(moving_plate(8), "m.toml"));
  EXPECT_EQ(partial(coverage(sharp, 0)), 0);
  EXPECT_GE(partial(coverage(blurred, 0)), 2);
  // On average the plate sits where it is at mid-exposure (t = 2 ms): x = -0.5 + 30 * 0.002
  // = -0.44 m, u = cx + fx x / z = 39.5 - 40 * 0.44 / 3. Eight time samples find that to a
  // few hundredths of a pixel; one sample only to the half-pixel its binary edges allow.
  const double expected_u = 39.5 - 40 * 0.44 / 3;
  EXPECT_NEAR(centroid_u(coverage(blurred, 0), 80), expected_u, 0.05);
  EXPECT_NEAR(centroid_u(coverage(sharp, 0), 80), expected_u, 0.5);
}
