// Optical and scene flow ground truth and the camera's per-frame poses, against closed forms:
// an object that translates or turns (its points' motion is known), a camera that moves
// forward (every point's depth drops by the step), a distorted lens over a still scene (no
// flow), the last frame's step of one frame period, and meta.json's camera_to_world against
// the interpolated keys.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iterator>
#include <string>

#include "test_util.h"
#include "tof/io/meta.h"
#include "tof/simulator.h"

namespace tof {
namespace {

// A 10 fps sequence of `frames`, 64x48 at 60 degrees, noise off, a wall at z = -1 and the
// given camera keys and further tables.
SceneDesc flow_scene(const std::string& camera, const std::string& tables, int frames = 2,
                     const std::string& sensor_extra = "") {
  return parse_scene_text(R"(format = 1
[sensor]
resolution = [64, 48]
fov_deg = 60.0
frame_rate_hz = 10.0
exposure_time_s = 1e-4
noise = false
)" + sensor_extra +
                              "\n[sequence]\nframes = " + std::to_string(frames) + "\n[camera]\n" + camera + R"(
[[light]]
power_w = 1.0
[[object]]
name = "wall"
shape = "plane"
size = [20.0, 20.0]
position = [0.0, 0.0, -1.0]
)" + tables,
                          "flow.toml");
}

struct Flows {
  Frame frame;
  const float* flow;
  const float* scene_flow;
  const float* depth;
  const int32_t* object;
};

Flows render_flows(const Simulator& sim, int frame_index) {
  Flows f{sim.render(frame_index), nullptr, nullptr, nullptr, nullptr};
  sim.add_flow(f.frame);
  f.flow = f.frame.channels.at("flow").data<float>();
  f.scene_flow = f.frame.channels.at("scene_flow").data<float>();
  f.depth = f.frame.channels.at("gt_depth").data<float>();
  f.object = f.frame.channels.at("object_id").data<int32_t>();
  return f;
}

TEST(Flow, ATranslatingBoxMovesByFxTimesItsStepOverDepth) {
  // The box moves +1 m/s in x; frames 0.1 s apart: 0.1 m of motion in the camera's x.
  const Simulator sim(flow_scene("position = [0.0, 0.0, 3.0]\nlook_at = [0.0, 0.0, 0.0]", R"(
[[object]]
name = "box"
shape = "box"
size = [0.8, 0.8, 0.8]
keys = [ { time_s = 0.0, position = [0.0, 0.0, 0.0] }, { time_s = 1.0, position = [1.0, 0.0, 0.0] } ]
)"));
  const double step_m = sim.timing(1).gt_time_s - sim.timing(0).gt_time_s;
  ASSERT_NEAR(step_m, 0.1, 1e-12);
  const Flows f = render_flows(sim, 0);
  const double fx = sim.intrinsics().fx;
  int box_pixels = 0;
  for (int p = 0; p < 64 * 48; ++p) {
    if (f.object[p] == 1) {
      ++box_pixels;
      EXPECT_NEAR(f.scene_flow[3 * p], step_m, 1e-5);
      EXPECT_NEAR(f.scene_flow[3 * p + 1], 0.0, 1e-6);
      EXPECT_NEAR(f.scene_flow[3 * p + 2], 0.0, 1e-6);
      EXPECT_NEAR(f.flow[2 * p], fx * step_m / f.depth[p], 1e-3) << p;
      EXPECT_NEAR(f.flow[2 * p + 1], 0.0, 1e-4);
    } else if (f.object[p] == 0) {
      EXPECT_NEAR(f.flow[2 * p], 0.0, 1e-4);  // the wall stands still (float hit points)
      EXPECT_NEAR(f.scene_flow[3 * p + 2], 0.0, 1e-6);
    }
  }
  EXPECT_GT(box_pixels, 100);
}

TEST(Flow, ACameraMovingForwardBringsEveryPointCloserByItsStep) {
  // 1 m/s towards the wall; a pixel's point at depth z appears at cx + (u - cx) z / (z - 0.1).
  const Simulator sim(flow_scene(
      "look_at = [0.0, 0.0, -1.0]\nkeys = [ { time_s = 0.0, position = [0.0, 0.0, 3.0] }, { time_s = 1.0, position = "
      "[0.0, 0.0, 2.0] } ]",
      ""));
  const Flows f = render_flows(sim, 0);
  const Intrinsics& k = sim.intrinsics();
  for (int v = 0; v < 48; ++v)
    for (int u = 0; u < 64; ++u) {
      const int p = v * 64 + u;
      ASSERT_EQ(f.object[p], 0);
      const double z = f.depth[p];
      EXPECT_NEAR(f.scene_flow[3 * p + 2], -0.1, 1e-5);
      EXPECT_NEAR(f.scene_flow[3 * p], 0.0, 1e-5);
      EXPECT_NEAR(f.flow[2 * p], (u - k.cx) * z / (z - 0.1) - (u - k.cx), 2e-3);
      EXPECT_NEAR(f.flow[2 * p + 1], (v - k.cy) * z / (z - 0.1) - (v - k.cy), 2e-3);
    }
}

TEST(Flow, ATurningObjectsPointsMoveOnCircles) {
  // A plate facing the camera turns about the view axis at 90 deg/s: between frames each of
  // its points turns by 9 degrees about the axis, at its own radius.
  const Simulator sim(flow_scene("position = [0.0, 0.0, 3.0]\nlook_at = [0.0, 0.0, 0.0]", R"(
[[object]]
name = "plate"
shape = "plane"
size = [1.5, 1.5]
keys = [ { time_s = 0.0 }, { time_s = 1.0, orientation = { axis = [0.0, 0.0, 1.0], angle_deg = 90.0 } } ]
)"));
  const Flows f = render_flows(sim, 0);
  const Intrinsics& k = sim.intrinsics();
  const double angle = 9.0 * M_PI / 180.0;
  int plate = 0;
  for (int v = 0; v < 48; ++v)
    for (int u = 0; u < 64; ++u) {
      const int p = v * 64 + u;
      if (f.object[p] != 1) continue;
      ++plate;
      // The point in the camera frame (x right, y down): world x = X, world y = -Y.
      const double z = f.depth[p], x = (u - k.cx) / k.fx * z, y = (v - k.cy) / k.fy * z;
      // Turning +90 deg about world +z is, seen with y down, turning by -angle.
      const double x2 = std::cos(angle) * x + std::sin(angle) * y, y2 = -std::sin(angle) * x + std::cos(angle) * y;
      EXPECT_NEAR(f.scene_flow[3 * p], x2 - x, 2e-5);
      EXPECT_NEAR(f.scene_flow[3 * p + 1], y2 - y, 2e-5);
      EXPECT_NEAR(f.flow[2 * p], k.fx * x2 / z + k.cx - u, 2e-3);
      EXPECT_NEAR(f.flow[2 * p + 1], k.fy * y2 / z + k.cy - v, 2e-3);
    }
  EXPECT_GT(plate, 100);
}

TEST(Flow, NothingHitIsNaNAndAStillSceneThroughADistortedLensHasNoFlow) {
  // No wall behind: the pixels beside the plate see nothing. The lens distorts strongly, so a
  // still scene's zero flow checks that the projection applies the distortion the rays undid.
  SceneDesc desc = flow_scene("position = [0.0, 0.0, 3.0]\nlook_at = [0.0, 0.0, 0.0]", "", 1,
                              "distortion = [-0.3, 0.1, 0.001, -0.002, 0.0]");
  desc.objects[0].size = Vec3d{1.0, 1.0, 1.0};
  desc.objects[0].position = Vec3d{0.0, 0.0, 0.0};
  const Simulator sim(std::move(desc));
  const Flows f = render_flows(sim, 0);
  int hit = 0, missed = 0;
  for (int p = 0; p < 64 * 48; ++p) {
    if (f.object[p] < 0) {
      ++missed;
      EXPECT_TRUE(std::isnan(f.flow[2 * p]) && std::isnan(f.flow[2 * p + 1]));
      EXPECT_TRUE(std::isnan(f.scene_flow[3 * p]) && std::isnan(f.scene_flow[3 * p + 2]));
    } else {
      ++hit;
      EXPECT_NEAR(f.flow[2 * p], 0.0, 1e-4);
      EXPECT_NEAR(f.flow[2 * p + 1], 0.0, 1e-4);
      EXPECT_NEAR(f.scene_flow[3 * p], 0.0, 1e-6);
    }
  }
  EXPECT_GT(hit, 50);
  EXPECT_GT(missed, 50);
}

TEST(Flow, TheLastFrameStepsOneFramePeriod) {
  const Simulator sim(flow_scene(
      "look_at = [0.0, 0.0, -1.0]\nkeys = [ { time_s = 0.0, position = [0.0, 0.0, 3.0] }, { time_s = 1.0, position = "
      "[0.0, 0.0, 2.0] } ]",
      "", 3));
  EXPECT_DOUBLE_EQ(sim.flow_time_s(0), sim.timing(1).gt_time_s);
  EXPECT_DOUBLE_EQ(sim.flow_time_s(2), sim.timing(2).gt_time_s + 0.1);
  const Flows f = render_flows(sim, 2);
  EXPECT_NEAR(f.scene_flow[3 * (24 * 64 + 32) + 2], -0.1, 1e-5);
}

TEST(CameraPoses, MetaCarriesTheInterpolatedPosePerFrameAndExposure) {
  const Simulator sim(flow_scene(
      "look_at = [0.0, 0.0, -1.0]\nkeys = [ { time_s = 0.0, position = [0.0, 0.0, 3.0], look_at = [0.0, 0.0, -1.0] }, "
      "{ time_s = 1.0, position = [1.0, 0.0, 3.0], look_at = [1.0, 0.0, -1.0] } ]",
      "", 3));
  RunInfo run;
  run.camera_to_world = [&](double t) { return sim.camera_to_world(t); };
  const nlohmann::json meta = make_meta(sim.desc(), sim.intrinsics(), run);
  for (int i = 0; i < 3; ++i) {
    const nlohmann::json& frame = meta["frames"][size_t(i)];
    const double t = frame["gt_time_s"];
    const nlohmann::json& m = frame["camera_to_world"];
    // Linear keys: x = t; looking along -z (the OpenCV z is world -z, y is world -y).
    EXPECT_NEAR(m[0][3].get<double>(), t, 1e-12);
    EXPECT_NEAR(m[2][3].get<double>(), 3.0, 1e-12);
    EXPECT_NEAR(m[2][2].get<double>(), -1.0, 1e-12);
    EXPECT_NEAR(m[1][1].get<double>(), -1.0, 1e-12);
    EXPECT_EQ(m[3], nlohmann::json({0.0, 0.0, 0.0, 1.0}));
    ASSERT_EQ(frame["exposures"].size(), 4u);
    for (const nlohmann::json& e : frame["exposures"]) {
      const double middle = e["start_time_s"].get<double>() + 0.5 * e["duration_s"].get<double>();
      EXPECT_NEAR(e["camera_to_world"][0][3].get<double>(), middle, 1e-12);
    }
  }
  // The file tofsim writes holds the same, streamed frame by frame.
  const test::TempDir dir;
  const std::string path = dir.path() + "/meta.json";
  write_meta_file(path, make_meta(sim.desc(), sim.intrinsics(), run, false), sim.desc(), 0, run.camera_to_world);
  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(bytes, meta_text(meta));
  EXPECT_THAT(bytes, ::testing::HasSubstr("\"camera_to_world\": [[1.0, "));  // a matrix on one line
  // The exposures of a frame are taken at different times: their poses differ.
  EXPECT_NE(meta["frames"][0]["exposures"][0]["camera_to_world"][0][3],
            meta["frames"][0]["exposures"][3]["camera_to_world"][0][3]);
}

}  // namespace
}  // namespace tof
