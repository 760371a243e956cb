// A frame in which nothing moves is traced once: every exposure's sample stages run on one
// gathering per temporal sample, and with pixel-centre samples the ground truth comes from the
// same rays. Its bytes must be those of tracing each phase image at its own time (the
// simulator's debug switch) and match a scene whose keys hold everything still.
#include <gtest/gtest.h>

#include <cstring>
#include <string>

#include "test_util.h"
#include "tof/simulator.h"

namespace tof {
namespace {

std::string scene_with(const std::string& sampling, const std::string& sensor_extra = "",
                       const std::string& sphere_extra = "") {
  return R"(format = 1
[sensor]
resolution = [40, 30]
fov_deg = 60.0
ambient_w_m2 = 2.0
)" + sensor_extra +
         "[sampling]\n" + sampling + R"(
[sequence]
frames = 2
[[light]]
offset = [0.05, 0.0, 0.0]
[[object]]
name = "wall"
shape = "plane"
size = [6.0, 6.0]
position = [0.0, 0.0, -3.0]
nir_reflectivity = 0.7
[[object]]
name = "ball"
shape = "sphere"
radius = 0.5
position = [0.3, -0.2, -2.0]
)" + sphere_extra;
}

// Every channel of frame `k` rendered the shared way and the old way.
void expect_same_bytes_as_traced_apart(const std::string& text, const std::string& what) {
  test::TempDir dir;
  Simulator shared(parse_scene_file(dir.write("scene.toml", text)), 7);
  Simulator apart(parse_scene_file(dir.path() + "/scene.toml"), 7);
  apart.set_trace_each_exposure(true);
  for (int k = 0; k < 2; ++k) {
    const Frame a = shared.render(k), b = apart.render(k);
    ASSERT_EQ(a.channels.size(), b.channels.size()) << what;
    auto ib = b.channels.begin();
    for (const auto& [name, channel] : a.channels) {
      ASSERT_EQ(name, ib->first) << what;  // the same channels in the same order
      ASSERT_EQ(channel.bytes.size(), ib->second.bytes.size()) << what << " " << name;
      EXPECT_EQ(0, std::memcmp(channel.bytes.data(), ib->second.bytes.data(), channel.bytes.size()))
          << what << ": channel " << name << " of frame " << k;
      ++ib;
    }
  }
}

TEST(StaticFrames, TracedOnceGiveTheBytesOfTracingEachExposureAtItsOwnTime) {
  // One pixel-centre sample: the ground truth comes from the gathering too.
  expect_same_bytes_as_traced_apart(scene_with("spatial = 1"), "1 sample");
  expect_same_bytes_as_traced_apart(scene_with("spatial = 2\ntemporal = 3"), "2x2 samples, 3 temporal");
  expect_same_bytes_as_traced_apart(scene_with("spatial = 1\nbounces = 1\nindirect_samples = 4"), "one bounce");
  expect_same_bytes_as_traced_apart(scene_with("spatial = 1", "distortion = [-0.2, 0.05, 0.0, 0.0, 0.0]\n"),
                                    "a distorted lens");
  expect_same_bytes_as_traced_apart(scene_with("spatial = 1", "modulation_frequencies_hz = [20e6, 80e6]\n"),
                                    "two frequencies");
  // A moving object: the timer unit as always (the switch changes nothing).
  expect_same_bytes_as_traced_apart(scene_with("spatial = 1", "",
                                               "keys = [ { time_s = 0.0, position = [0.3, -0.2, -2.0] }, { time_s = "
                                               "1.0, position = [0.8, -0.2, -2.0] } ]\n"),
                                    "moving");
}

TEST(StaticFrames, MatchAFrameWhoseKeysHoldEverythingStill) {
  // Keys that stand still make the scene count as animated (each exposure traced at its own
  // time, the ground truth apart); interpolating equal keys may round in the last bit, so the
  // comparison allows for that.
  test::TempDir dir;
  const std::string held =
      "keys = [ { time_s = 0.0, position = [0.3, -0.2, -2.0] }, { time_s = 1.0, position = [0.3, -0.2, -2.0] } ]\n";
  const Frame still = Simulator(parse_scene_file(dir.write("still.toml", scene_with("spatial = 1"))), 3).render(1);
  const Frame keyed =
      Simulator(parse_scene_file(dir.write("held.toml", scene_with("spatial = 1", "", held))), 3).render(1);
  for (const char* name : {"gt_depth", "gt_distance", "reflectivity", "phase_0", "phase_3", "amplitude", "distance"}) {
    const Channel &a = still.channels.at(name), &b = keyed.channels.at(name);
    for (size_t i = 0; i < a.element_count(); ++i) {
      const float x = a.data<float>()[i], y = b.data<float>()[i];
      ASSERT_NEAR(x, y, 1e-4f * std::abs(y) + 1e-6f) << name << " at " << i;
    }
  }
}

}  // namespace
}  // namespace tof
