#pragma once
// Light paths beyond the direct one (docs/physics.md, "Light transport"): from a camera-ray
// hit x_0, paths x_0 -> x_1 -> ... sampled by the materials, with next-event estimation to
// every illuminator at every vertex and image sources through planar mirrors. Each light
// path becomes one *return*: its illuminator, its exact optical length and its radiance at
// x_0 towards the camera per unit radiant intensity. A template on the posed scene's type
// (traced_scene.h): it traces through the scene's two ray queries, which inline into its loops,
// so every backend shares the tracer without a call per ray through an interface. Its members
// are in path_tracer_impl.h, instantiated in the backend's file. Private to src/render.
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "tof/render/renderer.h"
#include "tof/render/sample_buffer.h"
#include "traced_scene.h"

namespace tof {

struct PathLight {
  Eigen::Vector3f position;
  const LightPlacement* placement = nullptr;  // its emission (cone, profile); the view's, which outlives the tracer
};

struct PathSettings {
  int bounces = 0;   // reflections allowed between the illuminator and x_0
  int paths = 1;     // paths per camera hit
  uint64_t key = 0;  // the seed and frame: paths are a function of (key, pixel, sample, path)
  int temporal_index = 0;
};

struct CameraHit {
  Eigen::Vector3f point, geometric_normal, shading_normal;  // normals face the camera
  Eigen::Vector3f wo;                                       // unit, towards the camera (or the lens point)
  unsigned instance = 0, prim = 0;
  float reflectivity = 0;
  float camera_path_m = 0;  // from x_0 to the optical centre, as the sample's distance_m
  int pixel = 0, sample = 0;
};

template <TracedSceneType Scene>
class PathTracer {
 public:
  PathTracer(const Scene& scene, std::vector<PathLight> lights, PathSettings settings);
  // Appends the returns of one camera hit: its direct light when its material is not
  // Lambertian (a Lambertian one's is the sample's light_* fields), light that reaches it
  // through planar mirrors, and the paths of 1 .. bounces reflections.
  void trace(const CameraHit& hit, std::vector<PathReturn>& out) const;
  // Rays this tracer has cast: path continuations and image-source probes, and shadow rays.
  uint64_t indirect_rays() const { return indirect_rays_; }
  uint64_t shadow_rays() const { return shadow_rays_; }

 private:
  struct Vertex;
  // (The callers keep paths within `bounces`: an image source adds one reflection.)
  void next_event(const Vertex& v, float throughput, float path_m, std::vector<PathReturn>& out) const;
  void image_sources(const Vertex& v, float throughput, float path_m, std::vector<PathReturn>& out) const;
  bool occluded(const Eigen::Vector3f& from, const Eigen::Vector3f& normal, const Eigen::Vector3f& to) const;
  // The first surface along an unbounded ray.
  bool first_hit(const Eigen::Vector3f& origin, const Eigen::Vector3f& direction, RayHit& hit) const;
  // The light's relative intensity towards `towards` (unit, from the light): 0 outside its cone or profile.
  float emission(const PathLight& light, const Eigen::Vector3f& towards) const;

  const Scene& scene_;
  std::vector<PathLight> lights_;
  PathSettings settings_;
  mutable uint64_t indirect_rays_ = 0, shadow_rays_ = 0;  // one tracer serves one tile, one thread
};

}  // namespace tof
