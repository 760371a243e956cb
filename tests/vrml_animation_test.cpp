// VRML97 animation against the specification's formulas (ISO/IEC 14772-1, 6.50 TimeSensor,
// 6.39 PositionInterpolator, 6.32 OrientationInterpolator, 6.44 ScalarInterpolator).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "test_util.h"
#include "tof/import/model_loader.h"
#include "tof/simulator.h"

using namespace tof;

namespace tof {
double time_sensor_fraction(double cycle_interval_s, bool loop, double start_time_s, double stop_time_s, bool enabled,
                            double time_s);
}

namespace {

const char* kSlider = R"(#VRML V2.0 utf8
Transform { scale 2 2 2 children [
  DEF Mover Transform { translation 0 0 -1 children Shape { geometry Box { size 0.1 0.1 0.1 } } }
] }
Transform { translation 0 -0.5 0 children Shape { geometry Box { size 0.2 0.2 0.2 } } }
DEF Clock TimeSensor { cycleInterval 2 loop TRUE }
DEF Path PositionInterpolator { key [ 0 0.5 1 ] keyValue [ 0 0 0, 1 0 0, 1 3 0 ] }
ROUTE Clock.fraction_changed TO Path.set_fraction
ROUTE Path.value_changed TO Mover.set_translation
)";

Eigen::Vector3d origin_of(const Model& m, double t) { return m.animation->part_frames(t).at(0).translation(); }

}  // namespace

TEST(VrmlAnimation, TimeSensorFraction) {
  // Looping: (t - start) / cycle, wrapped; 1 (not 0) at whole cycles after the start.
  EXPECT_DOUBLE_EQ(time_sensor_fraction(2, true, 0, 0, true, 0.5), 0.25);
  EXPECT_DOUBLE_EQ(time_sensor_fraction(2, true, 0, 0, true, 2.5), 0.25);
  EXPECT_DOUBLE_EQ(time_sensor_fraction(2, true, 0, 0, true, 4.0), 1.0);
  EXPECT_DOUBLE_EQ(time_sensor_fraction(2, true, 0, 0, true, 0.0), 0.0);
  // One cycle, then it stops at 1.
  EXPECT_DOUBLE_EQ(time_sensor_fraction(2, false, 1, 0, true, 2.0), 0.5);
  EXPECT_DOUBLE_EQ(time_sensor_fraction(2, false, 1, 0, true, 9.0), 1.0);
  // Before its start, or disabled, it has not fired.
  EXPECT_LT(time_sensor_fraction(2, true, 1, 0, true, 0.5), 0);
  EXPECT_LT(time_sensor_fraction(2, true, 0, 0, false, 0.5), 0);
  // A stopTime after the start freezes it at the stop.
  EXPECT_DOUBLE_EQ(time_sensor_fraction(2, true, 0, 3.0, true, 10.0), 0.5);
}

TEST(VrmlAnimation, InterpolatorsDriveTransformsThroughRoutes) {
  test::TempDir dir;
  Model m = load_model(dir.write("slider.wrl", kSlider));
  ASSERT_EQ(m.parts.size(), 1u);                   // the box under Mover
  EXPECT_EQ(m.static_mesh.triangle_count(), 12u);  // the other box
  ASSERT_TRUE(m.animation);
  // The part's frame is the parent scale 2 times Mover's translation: at fraction f the
  // interpolated value, scaled by 2.
  EXPECT_LT((origin_of(m, 0.25) - Eigen::Vector3d(2 * 0.25, 0, 0)).norm(),
            1e-6);                                                         // f = 0.125: 0.25 of the way to key 0.5
  EXPECT_LT((origin_of(m, 1.0) - Eigen::Vector3d(2, 0, 0)).norm(), 1e-6);  // f = 0.5
  EXPECT_LT((origin_of(m, 1.5) - Eigen::Vector3d(2, 3, 0)).norm(), 1e-6);  // f = 0.75
  EXPECT_LT((origin_of(m, 3.0) - Eigen::Vector3d(2, 0, 0)).norm(), 1e-6);  // loop: f = 0.5 again
  // Any order, same answer.
  const Eigen::Vector3d first = origin_of(m, 0.7);
  origin_of(m, 1.9);
  EXPECT_EQ(origin_of(m, 0.7), first);
  // The part's geometry sits in its own frame: the box is centred on the part origin.
  auto [lo, hi] = m.parts[0].bounds();
  EXPECT_NEAR((lo + hi).norm(), 0.0, 1e-6);
  EXPECT_NEAR(hi.x() - lo.x(), 0.1, 1e-6);
}

TEST(VrmlAnimation, OrientationScalarChainsAndStart) {
  test::TempDir dir;
  Model m = load_model(dir.write("spin.wrl", R"(#VRML V2.0 utf8
DEF Spinner Transform { rotation 1 0 0 0.3 children Shape { geometry Box { size 1 0.1 0.1 } } }
DEF Clock TimeSensor { cycleInterval 4 loop FALSE startTime 1 }
DEF Ease ScalarInterpolator { key [ 0 1 ] keyValue [ 0 0.5 ] }
DEF Turn OrientationInterpolator { key [ 0 1 ] keyValue [ 0 1 0 0, 0 1 0 3 ] }
ROUTE Clock.fraction_changed TO Ease.set_fraction
ROUTE Ease.value_changed TO Turn.set_fraction
ROUTE Turn.value_changed TO Spinner.set_rotation
)"));
  ASSERT_EQ(m.parts.size(), 1u);
  auto angle_about_y = [&](double t) {
    Eigen::Matrix3d r = m.animation->part_frames(t).at(0).linear();
    Eigen::AngleAxisd aa(r);
    return aa.angle() * (aa.axis().y() >= 0 ? 1 : -1);
  };
  // Before the start the file's rotation (0.3 rad about x) stands.
  Eigen::AngleAxisd before(Eigen::Matrix3d(m.animation->part_frames(0.5).at(0).linear()));
  EXPECT_NEAR(before.angle(), 0.3, 1e-6);
  EXPECT_NEAR(std::abs(before.axis().x()), 1.0, 1e-6);
  // t = 3: sensor fraction 0.5, eased to 0.25, so a quarter of 3 rad about y.
  EXPECT_NEAR(angle_about_y(3.0), 0.75, 1e-5);
  // After the single cycle: fraction 1, eased 0.5, so 1.5 rad, held.
  EXPECT_NEAR(angle_about_y(20.0), 1.5, 1e-5);
}

TEST(VrmlAnimation, ObjectMovesBetweenFramesInARender) {
  test::TempDir dir;
  dir.write("slider.wrl", kSlider);
  // The camera looks down -z at the slider 3 m away. For t <= 1 s the fraction is t / 2 and
  // the interpolated x is 2 (t / 2) = t; the parent scale makes it 2 t in the file's frame.
  std::string scene = dir.write("scene.toml", R"(format = 1
[sensor]
resolution = [101, 21]
fx = 50.0
fy = 50.0
frame_rate_hz = 4.0
[sequence]
frames = 3
[[object]]
name = "slider"
file = "slider.wrl"
position = [0.0, 0.0, -3.0]
)");
  Simulator sim(parse_scene_file(scene));
  for (int f = 0; f < 3; ++f) {
    Frame frame = sim.render(f);
    const double t = sim.timing(f).gt_time_s;
    const int32_t* id = frame.channels.at("object_id").data<int32_t>();
    const float* depth = frame.channels.at("gt_depth").data<float>();
    // The mover spans rows 10 +- 3 (y = 0); the static box sits lower (y = -0.5, rows 15..21).
    double sum = 0, n = 0, nearest = 1e9;
    for (int v = 6; v <= 13; ++v)
      for (int u = 0; u < 101; ++u)
        if (id[v * 101 + u] == 0) {
          sum += u;
          nearest = std::min(nearest, double(depth[v * 101 + u]));
          ++n;
        }
    ASSERT_GT(n, 0) << "frame " << f;
    EXPECT_NEAR(nearest, 2.9, 1e-4);  // the box's front face (its sides show too, off axis)
    EXPECT_NEAR(sum / n, 50.0 + 50.0 * (2 * t) / 2.9, 0.6) << "frame " << f;
  }
}
