#pragma once
// PathTracer's members (path_tracer.h), for the file of a backend that instantiates the tracer
// for its scene type: `template class PathTracer<MyPosedScene>;`. The scene's ray queries are
// then inlined into the tracer's loops. Private to src/render.
#include "path_tracer.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "tof/core/random.h"

namespace tof {

// A path vertex: a surface point with normals that face the side the path arrived from.
template <TracedSceneType Scene>
struct PathTracer<Scene>::Vertex {
  Eigen::Vector3f p, g, n, wo;
  const MaterialModel* material = nullptr;
  SurfaceParams surface;
};

namespace path_tracing {

inline constexpr float kOneBelowOne = 0x1.fffffep-1f;

inline float unit_float(uint64_t bits) { return float(bits >> 40) * 0x1.0p-24f; }

// Van der Corput's radical inverse in base 2: the second coordinate of Hammersley's points.
inline float radical_inverse_2(uint32_t i) {
  i = (i << 16) | (i >> 16);
  i = ((i & 0x00ff00ffu) << 8) | ((i & 0xff00ff00u) >> 8);
  i = ((i & 0x0f0f0f0fu) << 4) | ((i & 0xf0f0f0f0u) >> 4);
  i = ((i & 0x33333333u) << 2) | ((i & 0xccccccccu) >> 2);
  i = ((i & 0x55555555u) << 1) | ((i & 0xaaaaaaaau) >> 1);
  return float(i) * 0x1.0p-32f;
}

inline float wrap(float u) {
  u -= std::floor(u);
  return std::min(u, kOneBelowOne);
}

// Leaves a surface by a distance that a float hit point at the point's magnitude resolves: 32
// units in the last place of its largest coordinate (of 1 m below 1 m), above the hit's
// rounding and far below any geometry (3.8 um at 1 m, 3.8 mm at 1000 m). The path's length adds
// the true distance between vertices, so the offset moves where a ray starts, never how long
// the path is.
inline float surface_offset(const Eigen::Vector3f& p) { return 0x1.0p-18f * std::max(1.0f, p.cwiseAbs().maxCoeff()); }

}  // namespace path_tracing

template <TracedSceneType Scene>
PathTracer<Scene>::PathTracer(const Scene& scene, std::vector<PathLight> lights, PathSettings settings)
    : scene_(scene), lights_(std::move(lights)), settings_(settings) {}

template <TracedSceneType Scene>
float PathTracer<Scene>::emission(const PathLight& light, const Eigen::Vector3f& towards) const {
  return light.placement->emission(towards);
}

template <TracedSceneType Scene>
bool PathTracer<Scene>::occluded(const Eigen::Vector3f& from, const Eigen::Vector3f& normal,
                                 const Eigen::Vector3f& to) const {
  Eigen::Vector3f origin = from + normal * path_tracing::surface_offset(from);
  Eigen::Vector3f dir = to - origin;
  const float d = dir.norm();
  if (!(d > 0)) return false;
  dir /= d;
  ++shadow_rays_;
  return scene_.occluded(origin, dir, d * (1.0f - 1e-4f));
}

template <TracedSceneType Scene>
bool PathTracer<Scene>::first_hit(const Eigen::Vector3f& origin, const Eigen::Vector3f& direction, RayHit& hit) const {
  ++indirect_rays_;
  return scene_.first_hit(origin, direction, hit);
}

// Next-event estimation: the illuminators seen from v, each one return.
template <TracedSceneType Scene>
void PathTracer<Scene>::next_event(const Vertex& v, float throughput, float path_m,
                                   std::vector<PathReturn>& out) const {
  if (v.material->purely_specular()) return;
  for (size_t l = 0; l < lights_.size(); ++l) {
    const PathLight& light = lights_[l];
    const Eigen::Vector3f to = light.position - v.p;
    const float d = to.norm();
    if (!(d > 0)) continue;
    const Eigen::Vector3f wl = to / d;
    const float cos_n = v.n.dot(wl);
    // A light behind the surface (against the geometric normal) is blocked by it.
    if (v.g.dot(wl) <= 0 || cos_n <= 0) continue;
    const float emitted = emission(light, -wl);
    if (!(emitted > 0)) continue;
    const float f = v.material->eval(v.surface, v.n, v.wo, wl);
    if (f <= 0 || occluded(v.p, v.g, light.position)) continue;
    out.push_back({path_m + d, throughput * emitted * f * cos_n / (d * d), uint16_t(l)});
  }
}

// Light that reaches v by one reflection in a planar mirror: the illuminator's mirror image
// L' = L - 2 ((L - q).n) n lights v along the unfolded path, which must cross the mirror
// itself (not only its plane) with nothing in between.
template <TracedSceneType Scene>
void PathTracer<Scene>::image_sources(const Vertex& v, float throughput, float path_m,
                                      std::vector<PathReturn>& out) const {
  if (scene_.mirror_planes.empty() || v.material->purely_specular()) return;
  for (const MirrorPlane& mirror : scene_.mirror_planes) {
    const float side_p = mirror.normal.dot(v.p - mirror.point);
    if (std::abs(side_p) < 1e-6f) continue;  // v lies in the mirror's plane
    for (size_t l = 0; l < lights_.size(); ++l) {
      const PathLight& light = lights_[l];
      const float side_l = mirror.normal.dot(light.position - mirror.point);
      if (side_l * side_p <= 0) continue;  // the mirror cannot reflect this light towards v
      const Eigen::Vector3f image = light.position - 2.0f * side_l * mirror.normal;
      const Eigen::Vector3f to = image - v.p;
      const float unfolded = to.norm();
      const Eigen::Vector3f w = to / unfolded;
      const float cos_n = v.n.dot(w);
      if (v.g.dot(w) <= 0 || cos_n <= 0) continue;
      const float f = v.material->eval(v.surface, v.n, v.wo, w);
      if (f <= 0) continue;
      // The first surface along w must be this mirror, where the unfolded path meets its plane.
      const float expected_t = unfolded * side_p / (side_p + side_l);
      const Eigen::Vector3f origin = v.p + v.g * path_tracing::surface_offset(v.p);
      RayHit hit;
      if (!first_hit(origin, w, hit) || hit.instance != mirror.instance) continue;
      const Eigen::Vector3f m = origin + hit.t * w;
      if (std::abs(mirror.normal.dot(m - mirror.point)) > 1e-4f * std::max(1.0f, expected_t)) continue;
      const Eigen::Vector3f mirror_normal = side_l > 0 ? mirror.normal : Eigen::Vector3f(-mirror.normal);
      const Eigen::Vector3f from_light = (m - light.position).normalized();
      const float emitted = emission(light, from_light);
      if (!(emitted > 0) || occluded(m, mirror_normal, light.position)) continue;
      const PosedInstance& mirror_instance = scene_.instances[mirror.instance];
      const float fresnel = schlick_fresnel(mirror_instance.surface.params.specular, std::abs(mirror.normal.dot(w)));
      out.push_back(
          {path_m + unfolded, throughput * emitted * f * cos_n * fresnel / (unfolded * unfolded), uint16_t(l)});
    }
  }
}

template <TracedSceneType Scene>
void PathTracer<Scene>::trace(const CameraHit& hit, std::vector<PathReturn>& out) const {
  Vertex first;
  first.p = hit.point;
  first.g = hit.geometric_normal;
  first.n = hit.shading_normal;
  first.wo = hit.wo;
  const Surface& surface = scene_.instances[hit.instance].surface_of(hit.prim);
  first.material = surface.material;
  first.surface = surface.params;
  first.surface.albedo = hit.reflectivity * surface.albedo_scale;
  // Direct light, when the light_* fields (Lambert's law) do not describe it.
  if (!surface.lambertian) next_event(first, 1.0f, hit.camera_path_m, out);
  if (settings_.bounces < 1) return;
  image_sources(first, 1.0f, hit.camera_path_m, out);

  const uint64_t stream = uint64_t(RandomStream::light_paths);
  const uint64_t sample_key = uint64_t(hit.sample) | (uint64_t(settings_.temporal_index) << 16);
  // The first bounce's directions: Hammersley's points, shifted by one random offset per
  // camera sample (Cranley-Patterson rotation), so the paths of a sample are stratified and
  // their mean stays unbiased.
  const uint64_t shift = random_bits(settings_.key, stream, uint64_t(hit.pixel), sample_key, ~0ull);
  const float shift0 = path_tracing::unit_float(shift), shift1 = path_tracing::unit_float(mix64(shift));
  const int paths = settings_.paths;
  const float share = 1.0f / float(paths);
  for (int path = 0; path < paths; ++path) {
    const uint64_t path_bits = random_bits(settings_.key, stream, uint64_t(hit.pixel), sample_key, uint64_t(path));
    uint64_t dimension = 0;
    auto next_uniform = [&] {
      return path_tracing::unit_float(mix64(path_bits + 0x9E3779B97F4A7C15ull * ++dimension));
    };
    Vertex v = first;
    float throughput = share;  // this path's share of the pixel's radiance estimate
    float path_m = hit.camera_path_m;
    const size_t path_begin = out.size();
    uint8_t smooth = 0;  // how much of the path's light x_0 reflects diffusely, in 1/255
    for (int bounce = 1; bounce <= settings_.bounces; ++bounce) {
      float u0, u1;
      if (bounce == 1) {
        u0 = path_tracing::wrap((float(path) + 0.5f) / float(paths) + shift0);
        u1 = path_tracing::wrap(path_tracing::radical_inverse_2(uint32_t(path)) + shift1);
      } else {
        u0 = next_uniform(), u1 = next_uniform();
      }
      const float u2 = next_uniform();
      const std::optional<MaterialSample> s = v.material->sample(v.surface, v.n, v.wo, u0, u1, u2);
      if (!s || v.g.dot(s->wi) <= 0) break;
      if (bounce == 1)
        smooth = uint8_t(std::lround(
            255.0f *
            (s->delta ? 0.0f : std::clamp(v.material->diffuse_share(v.surface, v.n, v.wo, s->wi), 0.0f, 1.0f))));
      throughput *= s->weight;
      if (!(throughput > 0)) break;

      const Eigen::Vector3f origin = v.p + v.g * path_tracing::surface_offset(v.p);
      RayHit rh;
      if (!first_hit(origin, s->wi, rh)) break;

      // The new vertex, its normals turned towards where the path came from.
      const PosedInstance& instance = scene_.instances[rh.instance];
      const Mesh& mesh = *instance.mesh;
      const unsigned prim = rh.prim;
      Eigen::Vector3f g = instance.normal_to_world * rh.geometric_normal_object;
      Eigen::Vector3f n = g;
      if (!mesh.normals.empty()) {
        const auto& tri = mesh.triangles[prim];
        const Vec3f &n0 = mesh.normals[tri[0]], &n1 = mesh.normals[tri[1]], &n2 = mesh.normals[tri[2]];
        const float b1 = rh.u, b2 = rh.v, b0 = 1.0f - b1 - b2;
        n = instance.normal_to_world * Eigen::Vector3f(b0 * n0.x + b1 * n1.x + b2 * n2.x,
                                                       b0 * n0.y + b1 * n1.y + b2 * n2.y,
                                                       b0 * n0.z + b1 * n1.z + b2 * n2.z);
      }
      const float facing = g.dot(s->wi) > 0 ? -1.0f : 1.0f;
      g = g.normalized() * facing;
      n = n.normalized() * facing;
      if (!g.allFinite() || !n.allFinite()) break;
      if (n.dot(g) < 0) n = g;  // an interpolated normal that points into the surface
      const Eigen::Vector3f next = origin + rh.t * s->wi;
      path_m += (next - v.p).norm();  // from the surface point, not from the offset origin
      v.p = next;
      v.g = g;
      v.n = n;
      v.wo = -s->wi;
      const Surface& surface = instance.surface_of(prim);
      v.material = surface.material;
      v.surface = surface.params;
      v.surface.albedo = (instance.reflectivity ? *instance.reflectivity : mesh.reflectivity_at(prim, rh.u, rh.v)) *
                         surface.albedo_scale;

      next_event(v, throughput, path_m, out);
      if (bounce < settings_.bounces) image_sources(v, throughput, path_m, out);
      // Russian roulette from the third reflection on: a path continues with the probability
      // of its throughput relative to a full one and is divided by it, which keeps the
      // estimate unbiased while dim paths end early.
      if (bounce >= 3 && bounce < settings_.bounces) {
        const float survive = std::clamp(throughput / share, 0.05f, 1.0f);
        if (next_uniform() >= survive) break;
        throughput /= survive;
      }
    }
    for (size_t r = path_begin; r < out.size(); ++r) out[r].smooth_share = smooth;
  }
}

}  // namespace tof
