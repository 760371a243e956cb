// The ground-truth render against closed forms: a plane at a known distance and a sphere.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "test_util.h"
#include "tof/render/embree_renderer.h"
#include "tof/simulator.h"

using namespace tof;

namespace {

Frame render_scene(const std::string& toml, Intrinsics* k_out = nullptr) {
  Simulator sim(parse_scene_text(toml, "test.toml"));
  if (k_out) *k_out = sim.intrinsics();
  return sim.render(0);
}

// z component of the unit ray through (u, v), from the pinhole model written out here.
double ray_z(const Intrinsics& k, int u, int v) {
  double x = (u - k.cx) / k.fx, y = (v - k.cy) / k.fy;
  return 1.0 / std::sqrt(x * x + y * y + 1.0);
}

}  // namespace

TEST(GroundTruth, PlaneAtKnownDistance) {
  const double d = 2.5;
  Intrinsics k;
  Frame f = render_scene(R"(format = 1
[sensor]
resolution = [64, 48]
fov_deg = 70.0
[[object]]
name = "wall"
shape = "plane"
size = [20.0, 20.0]
position = [0.0, 0.0, -2.5]
nir_reflectivity = 0.3
)",
                         &k);
  EXPECT_NEAR(k.fx, 64 / (2 * std::tan(35.0 * M_PI / 180)), 1e-9);
  EXPECT_DOUBLE_EQ(k.cx, 31.5);
  EXPECT_DOUBLE_EQ(k.cy, 23.5);
  const float* depth = f.channels.at("gt_depth").data<float>();
  const float* distance = f.channels.at("gt_distance").data<float>();
  const float* normal = f.channels.at("gt_normal").data<float>();
  const int32_t* id = f.channels.at("object_id").data<int32_t>();
  const float* refl = f.channels.at("reflectivity").data<float>();
  for (int v = 0; v < 48; ++v)
    for (int u = 0; u < 64; ++u) {
      size_t p = size_t(v) * 64 + u;
      ASSERT_NEAR(depth[p], d, 2e-6 * d) << u << "," << v;
      ASSERT_NEAR(distance[p], d / ray_z(k, u, v), 2e-6 * d) << u << "," << v;
      // The wall faces the camera: -z in the OpenCV frame.
      ASSERT_NEAR(normal[3 * p + 2], -1.0f, 1e-6);
      ASSERT_EQ(id[p], 0);
      ASSERT_FLOAT_EQ(refl[p], 0.3f);
    }
}

TEST(GroundTruth, ExplicitIntrinsicsOffCentrePrincipalPoint) {
  Intrinsics k;
  Frame f = render_scene(R"(format = 1
[sensor]
resolution = [40, 30]
fx = 30.0
fy = 45.0
cx = 12.0
cy = 20.5
[[object]]
shape = "plane"
size = [50.0, 50.0]
position = [0.0, 0.0, -1.0]
)",
                         &k);
  const float* distance = f.channels.at("gt_distance").data<float>();
  for (int v = 0; v < 30; ++v)
    for (int u = 0; u < 40; ++u) ASSERT_NEAR(distance[v * 40 + u], 1.0 / ray_z(k, u, v), 3e-6);
  // The pixel at the principal point looks straight down the axis.
  EXPECT_NEAR(distance[30 * 0 + 12 + 40 * 20], 1.0 / ray_z(k, 12, 20), 1e-6);
}

TEST(GroundTruth, ImageOrientationAndObjectIds) {
  // A small plate above the optical axis must appear in the top rows (row 0 is the top), and
  // one to the right in the right columns.
  Frame f = render_scene(R"(format = 1
[sensor]
resolution = [21, 21]
fov_deg = 60.0
[[object]]
name = "up"
shape = "box"
size = [0.2, 0.2, 0.2]
position = [0.0, 0.8, -2.0]
[[object]]
name = "right"
shape = "sphere"
radius = 0.1
position = [0.8, 0.0, -2.0]
)");
  const int32_t* id = f.channels.at("object_id").data<int32_t>();
  auto at = [&](int u, int v) { return id[v * 21 + u]; };
  EXPECT_EQ(at(10, 10), -1);
  EXPECT_EQ(at(10, 3), 0);
  EXPECT_EQ(at(10, 17), -1);
  EXPECT_EQ(at(17, 10), 1);
  EXPECT_EQ(at(3, 10), -1);
  const float* distance = f.channels.at("gt_distance").data<float>();
  EXPECT_EQ(distance[10 * 21 + 10], 0.0f);  // nothing hit
}

TEST(GroundTruth, SphereCentreDistanceAndNormal) {
  Frame f = render_scene(R"(format = 1
[sensor]
resolution = [33, 33]
fov_deg = 40.0
[camera]
position = [1.0, 2.0, 3.0]
look_at = [1.0, 2.0, 0.0]
[[object]]
shape = "sphere"
radius = 0.5
position = [1.0, 2.0, 0.0]
)");
  const float* distance = f.channels.at("gt_distance").data<float>();
  const float* normal = f.channels.at("gt_normal").data<float>();
  const size_t centre = 16 * 33 + 16;
  EXPECT_NEAR(distance[centre], 2.5, 0.5 * 0.002);  // within the tessellation tolerance
  EXPECT_NEAR(normal[3 * centre + 2], -1.0, 1e-4);
  // Off centre, the normal tilts the way the surface does: a pixel right of centre sees a
  // surface facing right (+x) and towards the camera.
  const size_t right = 16 * 33 + 22;
  EXPECT_GT(normal[3 * right], 0.2f);
  EXPECT_LT(normal[3 * right + 2], 0.0f);
  double len = std::hypot(normal[3 * right], normal[3 * right + 1], normal[3 * right + 2]);
  EXPECT_NEAR(len, 1.0, 1e-5);
}

TEST(GroundTruth, BackFacesAreHitAndNormalsFaceCamera) {
  // A plane turned away from the camera (facing -z) is still hit, and its normal is flipped.
  Frame f = render_scene(R"(format = 1
[sensor]
resolution = [8, 8]
[[object]]
shape = "plane"
size = [10.0, 10.0]
position = [0.0, 0.0, -1.5]
orientation = { axis = [0.0, 1.0, 0.0], angle_deg = 180.0 }
)");
  const float* normal = f.channels.at("gt_normal").data<float>();
  const float* depth = f.channels.at("gt_depth").data<float>();
  for (int p = 0; p < 64; ++p) {
    ASSERT_NEAR(depth[p], 1.5f, 1e-5);
    ASSERT_NEAR(normal[3 * p + 2], -1.0f, 1e-5);
  }
}

TEST(GroundTruth, ScaledAndRotatedInstancesUseTheirTransform) {
  // A unit box scaled by 2 along z and rotated 90 degrees about y: its face toward the camera
  // is an x-face of the original box, 0.5 * 1 = 0.5 m in front of its centre.
  Frame f = render_scene(R"(format = 1
[sensor]
resolution = [9, 9]
fov_deg = 10.0
[[object]]
shape = "box"
size = [1.0, 1.0, 1.0]
scale = [1.0, 1.0, 2.0]
orientation = { axis = [0.0, 1.0, 0.0], angle_deg = 90.0 }
position = [0.0, 0.0, -5.0]
)");
  // Rotating +x by 90 degrees about y gives -z: the scaled z extent now lies along x, and the
  // face the camera sees is the original x-face at 0.5 m.
  EXPECT_NEAR(f.channels.at("gt_depth").data<float>()[4 * 9 + 4], 4.5f, 1e-5);
  EXPECT_NEAR(f.channels.at("gt_normal").data<float>()[3 * (4 * 9 + 4) + 2], -1.0f, 1e-5);
}

TEST(Scene, AModelFileIsLoadedOncePerProcessUntilItChanges) {
  test::TempDir dir;
  const std::string model = dir.path() + "/box.obj";
  auto write_box = [&](double half) {
    std::ofstream f(model);
    f << "v " << -half << " " << -half << " 0\nv " << half << " " << -half << " 0\nv " << half << " " << half
      << " 0\nf 1 2 3\n";
  };
  write_box(1.0);
  const std::string scene = "format = 1\n[[object]]\nname = \"m\"\nfile = \"box.obj\"\n";
  std::ofstream(dir.path() + "/s.toml") << scene;
  Scene a = build_scene(parse_scene_file(dir.path() + "/s.toml"));
  Scene b = build_scene(parse_scene_file(dir.path() + "/s.toml", {parse_override("sensor.fov_deg=40.0")}));
  EXPECT_EQ(a.objects[0].model.get(), b.objects[0].model.get());  // shared, not read again
  // A changed file (another size) is read again.
  write_box(2.0);
  std::filesystem::last_write_time(model, std::filesystem::last_write_time(model) + std::chrono::seconds(2));
  Scene c = build_scene(parse_scene_file(dir.path() + "/s.toml"));
  EXPECT_NE(c.objects[0].model.get(), a.objects[0].model.get());
  EXPECT_FLOAT_EQ(c.objects[0].model->static_mesh.positions[1].x, 2.0f);
}
