// The gathering stage, per sample, against closed forms.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>

#include "tof/render/embree_renderer.h"
#include "tof/sensor/pipeline.h"
#include "tof/simulator.h"

#include <atomic>

using namespace tof;

namespace {

struct Gathered {
  std::unique_ptr<Simulator> sim;
  SampleBuffer all;  // every sample of the image, in pixel order
};

// Gathers the whole image and stores the samples by (pixel, sample) so that results do not
// depend on the tile order.
Gathered gather_all(const std::string& toml, int tile_px = 16) {
  Gathered g;
  g.sim = std::make_unique<Simulator>(parse_scene_text(toml, "gather.toml"));
  const View view = g.sim->view_at(0.0);
  const int w = g.sim->intrinsics().width, h = g.sim->intrinsics().height, s = g.sim->pattern().count();
  g.all.resize(w * h * s, int(view.lights.size()));
  SampleBuffer& all = g.all;
  gather_image(
      g.sim->renderer(), view,
      [&](const Tile&, const SampleBuffer& b) {
        for (int i = 0; i < b.count; ++i) {
          const size_t j = size_t(b.pixel[i]) * s + b.sample[i];
          all.pixel[j] = b.pixel[i], all.sample[j] = b.sample[i], all.weight[j] = b.weight[i];
          all.hit[j] = b.hit[i], all.distance_m[j] = b.distance_m[i], all.depth_m[j] = b.depth_m[i];
          all.cos_axis[j] = b.cos_axis[i], all.position[j] = b.position[i], all.normal[j] = b.normal[i];
          all.geometric_normal[j] = b.geometric_normal[i], all.object_id[j] = b.object_id[i];
          all.material_id[j] = b.material_id[i], all.reflectivity[j] = b.reflectivity[i];
          for (int l = 0; l < b.lights; ++l) {
            all.light_distance_m[j * b.lights + l] = b.light_distance_m[size_t(i) * b.lights + l];
            all.light_cos[j * b.lights + l] = b.light_cos[size_t(i) * b.lights + l];
            all.light_visible[j * b.lights + l] = b.light_visible[size_t(i) * b.lights + l];
          }
        }
      },
      tile_px);
  return g;
}

const char* kWall = R"(format = 1
[sensor]
resolution = [24, 18]
fx = 20.0
fy = 22.0
cx = 11.0
cy = 9.5
[sampling]
spatial = 3
[[light]]
offset = [0.0, 0.0, 0.0]
[[light]]
offset = [0.3, -0.2, 0.1]
[[object]]
shape = "plane"
size = [20.0, 20.0]
position = [0.0, 0.0, -2.0]
)";

// A ball in front of the wall: a second instance, with vertex normals, in the same packets.
const char* kBall = R"(
[[object]]
name = "ball"
shape = "sphere"
radius = 0.3
position = [0.1, 0.0, -1.2]
)";

}  // namespace

TEST(Gather, PlaneSamplesMatchTheirOwnRays) {
  Gathered g = gather_all(kWall);
  const Intrinsics& k = g.sim->intrinsics();
  const SamplePattern& pattern = g.sim->pattern();
  ASSERT_EQ(pattern.count(), 9);
  const Eigen::Vector3d offset_light(0.3, -0.2, 0.1);  // rig frame = world frame here
  for (int j = 0; j < g.all.count; ++j) {
    ASSERT_EQ(g.all.hit[j], 1);
    const int u = g.all.pixel[j] % k.width, v = g.all.pixel[j] / k.width;
    const PixelSample& s = pattern[g.all.sample[j]];
    // The sample's own pinhole ray through (u + du, v + dv).
    const double x = (u + s.du - k.cx) / k.fx, y = (v + s.dv - k.cy) / k.fy;
    const double z = 1 / std::sqrt(x * x + y * y + 1);
    ASSERT_NEAR(g.all.distance_m[j], 2.0 / z, 2e-6 * 2 / z);
    ASSERT_NEAR(g.all.depth_m[j], 2.0, 1e-5);
    ASSERT_NEAR(g.all.cos_axis[j], z, 1e-6);
    // World hit point: OpenCV (x, y, 1) * 2 mapped to the rig frame (y and z flipped).
    const Vec3f& p = g.all.position[j];
    ASSERT_NEAR(p.x, 2 * x, 1e-5);
    ASSERT_NEAR(p.y, -2 * y, 1e-5);
    ASSERT_NEAR(p.z, -2.0, 1e-5);
    ASSERT_NEAR(g.all.normal[j].z, 1.0f, 1e-6);  // towards the camera
    // Light 0 at the optical centre: distance and cosine equal the camera ray's.
    ASSERT_NEAR(g.all.light_distance_m[2 * j], 2.0 / z, 1e-5);
    ASSERT_NEAR(g.all.light_cos[2 * j], z, 1e-5);
    ASSERT_EQ(g.all.light_visible[2 * j], 1);
    // Light 1, offset: |L - P| and the cosine at the surface, worked out here.
    const Eigen::Vector3d to_light = offset_light - Eigen::Vector3d(p.x, p.y, p.z);
    ASSERT_NEAR(g.all.light_distance_m[2 * j + 1], to_light.norm(), 1e-5);
    ASSERT_NEAR(g.all.light_cos[2 * j + 1], to_light.z() / to_light.norm(), 1e-5);
    ASSERT_EQ(g.all.light_visible[2 * j + 1], 1);
    ASSERT_NEAR(g.all.weight[j], 1.0 / 9, 1e-7);
  }
}

TEST(Gather, OffsetIlluminatorCastsShadows) {
  // A plate between the offset light and the wall: the wall behind it, seen from the light,
  // is dark; the same wall is lit by the light at the lens (the camera cannot see those
  // shadows); with shadows off nothing is dark.
  const std::string scene = R"(format = 1
[sensor]
resolution = [40, 40]
fov_deg = 60.0
[[light]]
offset = [0.0, 0.0, 0.0]
[[light]]
offset = [0.5, 0.0, 0.0]
[[object]]
name = "wall"
shape = "plane"
size = [10.0, 10.0]
position = [0.0, 0.0, -3.0]
[[object]]
name = "plate"
shape = "plane"
size = [0.3, 0.3]
position = [0.0, 0.0, -1.5]
)";
  for (bool shadows : {true, false}) {
    Gathered g = gather_all(scene + "[sampling]\nshadows = " + (shadows ? "true" : "false") + "\n");
    int wall = 0, dark_offset = 0, dark_centre = 0;
    for (int j = 0; j < g.all.count; ++j) {
      if (g.all.object_id[j] != 0) continue;
      ++wall;
      dark_centre += !g.all.light_visible[2 * j];
      dark_offset += !g.all.light_visible[2 * j + 1];
      if (shadows && !g.all.light_visible[2 * j + 1]) {
        // The shadow lies where the line from the light through the plate meets the wall:
        // the plate spans x in [-0.15, 0.15] at z = -1.5, the light is at x = 0.5, z = 0,
        // so on the wall (z = -3) the shadow spans x in [-0.8, -0.2].
        EXPECT_GE(g.all.position[j].x, -0.8f - 1e-3f);
        EXPECT_LE(g.all.position[j].x, -0.2f + 1e-3f);
      }
    }
    EXPECT_GT(wall, 1000);
    EXPECT_EQ(dark_centre, 0);
    if (shadows)
      EXPECT_GT(dark_offset, 10);
    else
      EXPECT_EQ(dark_offset, 0);
  }
}

TEST(Gather, DistortedLensHitsProjectBackToTheirPixels) {
  Gathered g = gather_all(R"(format = 1
[sensor]
resolution = [64, 48]
fx = 50.0
fy = 50.0
distortion = [-0.3, 0.09, 0.001, -0.002, 0.0]
[[object]]
shape = "plane"
size = [30.0, 30.0]
position = [0.0, 0.0, -1.0]
)");
  const Intrinsics& k = g.sim->intrinsics();
  double worst = 0;
  for (int j = 0; j < g.all.count; ++j) {
    const Vec3f& p = g.all.position[j];
    // OpenCV camera frame = (x, -y, -z) of the world here; project with the forward model.
    const double x = p.x / -p.z, y = -p.y / -p.z;
    const double r2 = x * x + y * y;
    const double radial = 1 - 0.3 * r2 + 0.09 * r2 * r2;
    const double xd = x * radial + 2 * 0.001 * x * y - 0.002 * (r2 + 2 * x * x);
    const double yd = y * radial + 0.001 * (r2 + 2 * y * y) + 2 * -0.002 * x * y;
    const double u = k.fx * xd + k.cx, v = k.fy * yd + k.cy;
    worst = std::max(worst, std::hypot(u - g.all.pixel[j] % k.width, v - g.all.pixel[j] / k.width));
    ASSERT_NEAR(g.all.depth_m[j], 1.0, 1e-5);
  }
  EXPECT_LT(worst, 2e-3);  // float32 hit positions limit this, not the lens model
}

TEST(Gather, DepthOfFieldBlursOnlyOutOfFocusEdges) {
  // A plate whose left edge crosses the image centre, 2 m away; the camera focuses at 2 m or
  // at 0.5 m. Coverage = weighted fraction of a pixel's samples that hit the plate.
  auto coverage_profile = [](double focus_m) {
    Gathered g = gather_all(R"(format = 1
[sensor]
resolution = [41, 5]
fov_deg = 20.0
depth_of_field = true
aperture_mm = 40.0
focus_distance_m = )" + std::to_string(focus_m) +
                            R"(
[sampling]
spatial = 2
lens = 4
[[object]]
shape = "plane"
size = [2.0, 2.0]
position = [1.0, 0.0, -2.0]
)");
    const int s = g.sim->pattern().count();
    std::vector<double> row(41, 0.0);
    for (int u = 0; u < 41; ++u)
      for (int i = 0; i < s; ++i) {
        const size_t j = size_t(2 * 41 + u) * s + i;
        if (g.all.object_id[j] == 0) row[u] += g.all.weight[j];
      }
    return row;
  };
  auto partial = [](const std::vector<double>& row) {
    int n = 0;
    for (double c : row) n += (c > 0.01 && c < 0.99);
    return n;
  };
  std::vector<double> sharp = coverage_profile(2.0), blurred = coverage_profile(0.5);
  EXPECT_LE(partial(sharp), 1);    // only the pixel the edge runs through
  EXPECT_GE(partial(blurred), 4);  // the edge spreads over several pixels
  EXPECT_NEAR(sharp[5], 0.0, 1e-9);
  EXPECT_NEAR(sharp[35], 1.0, 1e-9);
}

TEST(Gather, SameSamplesForAnyThreadCountAndTileSize) {
  const std::string scene = std::string(kWall) + kBall;
  Gathered reference = gather_all(scene, 16);
  for (int threads : {1, 2})
    for (int tile : {5, 32}) {
      tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
      Gathered g = gather_all(scene, tile);
      ASSERT_EQ(g.all.count, reference.all.count);
      for (int j = 0; j < g.all.count; ++j) {
        ASSERT_EQ(g.all.distance_m[j], reference.all.distance_m[j]);
        ASSERT_EQ(g.all.object_id[j], reference.all.object_id[j]);
        ASSERT_EQ(g.all.normal[j].x, reference.all.normal[j].x);
        ASSERT_EQ(g.all.light_visible[2 * j + 1], reference.all.light_visible[2 * j + 1]);
      }
    }
}

TEST(Gather, FillsOnlyTheRequestedValuesAndTheSameOnes) {
  // A wall (one instance, constant tables: the vectorised path) and a ball (vertex normals:
  // the per-lane path) in the same packets, an offset light with shadows.
  const std::string scene = std::string(kWall) + kBall;
  Gathered reference = gather_all(scene);
  const SampleFields wanted = SampleFields::none().add(SampleField::distance_m).add(SampleField::lights);
  View view = reference.sim->view_at(0.0);
  view.fields = wanted;
  const int per_pixel = reference.sim->pattern().count(), lights = int(view.lights.size());
  std::atomic<int> compared{0};
  gather_image(reference.sim->renderer(), view, [&](const Tile&, const SampleBuffer& b) {
    EXPECT_TRUE(b.fields == wanted);
    EXPECT_TRUE(b.position.empty() && b.normal.empty() && b.geometric_normal.empty() && b.object_id.empty() &&
                b.material_id.empty() && b.reflectivity.empty() && b.depth_m.empty());
    for (int i = 0; i < b.count; ++i) {
      const size_t j = size_t(b.pixel[i]) * per_pixel + b.sample[i];
      ASSERT_EQ(b.hit[i], reference.all.hit[j]);
      ASSERT_EQ(b.distance_m[i], reference.all.distance_m[j]);
      ASSERT_EQ(b.cos_axis[i], reference.all.cos_axis[j]);
      for (int l = 0; l < lights; ++l) {
        ASSERT_EQ(b.light_distance_m[size_t(i) * lights + l], reference.all.light_distance_m[j * lights + l]);
        ASSERT_EQ(b.light_cos[size_t(i) * lights + l], reference.all.light_cos[j * lights + l]);
        ASSERT_EQ(b.light_visible[size_t(i) * lights + l], reference.all.light_visible[j * lights + l]);
      }
      ++compared;
    }
  });
  EXPECT_EQ(compared.load(), reference.all.count);
  // Both paths ran: some samples hit the ball, some the wall, and the ball has vertex normals.
  int ball = 0, wall = 0;
  for (int j = 0; j < reference.all.count; ++j) (reference.all.object_id[j] == 1 ? ball : wall) += reference.all.hit[j];
  EXPECT_GT(ball, 50);
  EXPECT_GT(wall, 50);
}

// The renderer fills exactly what the pipeline's sample stages declare they read: the union of
// their reads, through the one list of gathered values (whatever stages the pipeline has).
TEST(Gather, PipelineAsksForWhatItsSampleStagesRead) {
  auto expected_of = [](const Pipeline& pipeline) {
    SampleFields fields = SampleFields::none();
    for (const std::string& name : pipeline.names()) {
      const StageInfo* info = StageRegistry::global().find(name);
      if (info->kind != StageKind::sample) continue;
      for (const std::string& read : info->reads)
        if (auto field = SampleFields::named(read)) fields.add(*field);
    }
    return fields;
  };
  const Pipeline pmd(SceneDesc{}, StageRegistry::global());
  EXPECT_EQ(pmd.sample_fields(), expected_of(pmd));
  // The same rule for a pipeline the scene lists itself.
  SceneDesc two;
  two.default_pipeline = false;
  two.pipeline = {StageDesc{.stage = "radiometry"}, StageDesc{.stage = "correlation"}};
  const Pipeline listed(two, StageRegistry::global());
  EXPECT_EQ(listed.sample_fields(), expected_of(listed));
  // Names are the gathered values' (light_cos is filled with the other light values); a
  // stage's own value is not gathered.
  EXPECT_EQ(SampleFields::named("light_cos"), SampleField::lights);
  EXPECT_EQ(SampleFields::named("light_signal_e"), std::nullopt);
}
