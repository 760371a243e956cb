// The path tracer is independent of Embree: a second backend, a brute-force ray caster over
// the same posed instances (every triangle, Moller-Trumbore), instantiates the same tracer, and
// both give the same light paths for the same camera hits.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "../src/render/embree_scene.h"
#include "../src/render/path_tracer_impl.h"  // the tracer's members, for this second instantiation
#include "tof/import/scene.h"
#include "tof/render/embree_renderer.h"
#include "tof/scene/scene_desc.h"

namespace tof {
namespace {

// Every ray against every triangle of every instance, in the instance's object space (an
// affine map keeps a ray's parameter t).
struct BruteForceScene final : TracedScene {
  std::vector<Eigen::Affine3f> world_to_object;

  bool first_hit(const Eigen::Vector3f& origin, const Eigen::Vector3f& direction, RayHit& hit) const {
    float best = std::numeric_limits<float>::infinity();
    for (size_t i = 0; i < instances.size(); ++i) {
      const Mesh& mesh = *instances[i].mesh;
      const Eigen::Vector3f o = world_to_object[i] * origin, d = world_to_object[i].linear() * direction;
      for (size_t t = 0; t < mesh.triangle_count(); ++t) {
        auto vertex = [&](int k) {
          const Vec3f& p = mesh.positions[mesh.triangles[t][k]];
          return Eigen::Vector3f(p.x, p.y, p.z);
        };
        const Eigen::Vector3f v0 = vertex(0), e1 = vertex(1) - v0, e2 = vertex(2) - v0;
        const Eigen::Vector3f p = d.cross(e2);
        const float det = e1.dot(p);
        if (std::abs(det) < 1e-12f) continue;
        const Eigen::Vector3f s = o - v0;
        const float u = s.dot(p) / det;
        const Eigen::Vector3f q = s.cross(e1);
        const float v = d.dot(q) / det;
        const float along = e2.dot(q) / det;
        if (u < 0 || v < 0 || u + v > 1 || !(along > 0) || along >= best) continue;
        best = along;
        hit = {unsigned(i), unsigned(t), along, u, v, e1.cross(e2)};
      }
    }
    return best < std::numeric_limits<float>::infinity();
  }

  bool occluded(const Eigen::Vector3f& origin, const Eigen::Vector3f& direction, float max_t) const {
    RayHit hit;
    return first_hit(origin, direction, hit) && hit.t < max_t;
  }
};

// A room: floor, back wall and a mirror on the side, a glossy back wall, light at the camera.
SceneDesc room() {
  return parse_scene_text(
      "format = 1\n[sensor]\nresolution = [4, 4]\nfx = 4.0\nfy = 4.0\ncx = 1.5\ncy = 1.5\nnoise = false\n"
      "[sampling]\nbounces = 3\nindirect_samples = 8\n"
      "[camera]\nposition = [0.0, 0.0, 2.0]\nlook_at = [0.0, 0.0, 0.0]\n"
      "[[object]]\nname = \"back\"\nshape = \"plane\"\nsize = [4.0, 4.0]\nposition = [0.0, 0.0, -1.0]\n"
      "material = \"glossy\"\nroughness = 0.3\n"
      "[[object]]\nname = \"floor\"\nshape = \"plane\"\nsize = [4.0, 4.0]\nposition = [0.0, -1.0, 1.0]\n"
      "orientation = { axis = [1.0, 0.0, 0.0], angle_deg = -90.0 }\nnir_reflectivity = 0.6\n"
      "[[object]]\nname = \"mirror\"\nshape = \"plane\"\nsize = [4.0, 4.0]\nposition = [1.5, 0.0, 1.0]\n"
      "orientation = { axis = [0.0, 1.0, 0.0], angle_deg = -90.0 }\nmaterial = \"mirror\"\n",
      "room.toml");
}

TEST(PathTracerBackends, ABruteForceSceneGivesEmbreesPaths) {
  const Scene scene = build_scene(room());
  const EmbreeRenderer renderer(scene);
  const auto posed = renderer.pose(0.0);
  const auto& embree = static_cast<const EmbreePosedScene&>(*posed);
  BruteForceScene brute;
  static_cast<TracedScene&>(brute) = embree;
  for (const Eigen::Affine3d& m : posed->instance_to_world) brute.world_to_object.push_back(m.inverse().cast<float>());
  ASSERT_EQ(brute.instances.size(), 3u);
  ASSERT_FALSE(brute.mirror_planes.empty());

  const LightPlacement light = [] {
    LightPlacement l;
    l.position_world = Eigen::Vector3d(0.0, 0.0, 2.0);
    l.axis_world = Eigen::Vector3d(0.0, 0.0, -1.0);
    return l;
  }();
  const std::vector<PathLight> lights = {{Eigen::Vector3f(0.0f, 0.0f, 2.0f), &light}};
  const PathSettings settings{3, 8, 1234, 0};
  const PathTracer<EmbreePosedScene> with_embree(embree, lights, settings);
  const PathTracer<BruteForceScene> with_brute(brute, lights, settings);

  // Camera hits found by the brute-force caster itself, from the camera over a fan of rays.
  const Eigen::Vector3f camera(0.0f, 0.0f, 2.0f);
  int hits = 0, paths_with_returns = 0;
  size_t returns = 0;
  std::vector<int> hits_on(3, 0);
  for (int k = 0; k < 40; ++k) {
    const Eigen::Vector3f direction =
        Eigen::Vector3f(0.5f * std::sin(0.37f * k), 0.6f * std::cos(0.23f * k) - 0.3f, -1.0f).normalized();
    RayHit first, seen_by_embree;
    SCOPED_TRACE(k);
    ASSERT_TRUE(embree.first_hit(camera, direction, seen_by_embree));
    ASSERT_TRUE(brute.first_hit(camera, direction, first));
    EXPECT_EQ(first.instance, seen_by_embree.instance);
    EXPECT_NEAR(first.t, seen_by_embree.t, 1e-5f);
    const PosedInstance& instance = brute.instances[first.instance];
    Eigen::Vector3f normal = (instance.normal_to_world * first.geometric_normal_object).normalized();
    if (normal.dot(direction) > 0) normal = -normal;
    CameraHit hit;
    hit.point = camera + first.t * direction;
    hit.geometric_normal = hit.shading_normal = normal;
    hit.wo = -direction;
    hit.instance = first.instance;
    hit.prim = first.prim;
    hit.reflectivity = instance.reflectivity.value_or(0.8f);
    hit.camera_path_m = first.t;
    hit.pixel = k;
    std::vector<PathReturn> a, b;
    with_embree.trace(hit, a);
    with_brute.trace(hit, b);
    ASSERT_EQ(a.size(), b.size());
    for (size_t r = 0; r < a.size(); ++r) {
      EXPECT_EQ(a[r].light, b[r].light);
      EXPECT_NEAR(a[r].path_m, b[r].path_m, 1e-4f * a[r].path_m);
      EXPECT_NEAR(a[r].gain_per_m2, b[r].gain_per_m2, 1e-3f * std::abs(a[r].gain_per_m2) + 1e-9f);
    }
    ++hits;
    ++hits_on[first.instance];
    returns += a.size();
    paths_with_returns += !a.empty();
  }
  EXPECT_EQ(hits, 40);
  EXPECT_GT(paths_with_returns, 30);
  EXPECT_GT(returns, 200u);  // next events along the paths
  EXPECT_GT(hits_on[0], 0);  // the glossy back wall (its direct light is a return too)
  EXPECT_GT(hits_on[1], 0);  // the floor
  // Both count the same rays.
  EXPECT_EQ(with_embree.indirect_rays(), with_brute.indirect_rays());
  EXPECT_EQ(with_embree.shadow_rays(), with_brute.shadow_rays());
}

}  // namespace
}  // namespace tof
