// Multipath frames. MultipathVsBare: a whole 4-phase frame of a closed room holding a
// 100k-triangle object, 176x144, 2 bounces x 4 paths, against a bare Embree loop that casts
// the same number of rays of the same kinds (camera packets, single bounce rays, single
// shadow rays) in the same scene, alternating within each iteration; the `ratio` counter is
// the frame's rays per second over the bare loop's. FramesPerSecond: whole frames across
// resolutions, bounces and paths.
//   ./build/bench/multipath_bench
#include <benchmark/benchmark.h>
#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include <fmt/format.h>

#include "bare_rays.h"
#include "tof/core/random.h"
#include "tof/render/embree_device.h"
#include "tof/render/embree_renderer.h"
#include "tof/scene/scene_desc.h"
#include "tof/simulator.h"

namespace {

using namespace tof;
namespace fs = std::filesystem;

// A bumpy sphere of about `triangles` triangles, radius 0.5 m, as an OBJ file.
std::string write_blob(int triangles) {
  const fs::path path = fs::temp_directory_path() / fmt::format("tofsim_multipath_blob_{}.obj", triangles);
  if (fs::exists(path)) return path.string();
  const int stacks = int(std::sqrt(triangles / 2.0)), slices = 2 * stacks;
  std::ofstream out(path);
  for (int j = 0; j <= stacks; ++j)
    for (int i = 0; i <= slices; ++i) {
      const double theta = M_PI * j / stacks, phi = 2 * M_PI * i / slices;
      const double r = 0.5 * (1 + 0.04 * std::sin(7 * phi) * std::sin(5 * theta));
      out << fmt::format("v {} {} {}\n", r * std::sin(theta) * std::cos(phi), r * std::cos(theta),
                         r * std::sin(theta) * std::sin(phi));
    }
  for (int j = 0; j < stacks; ++j)
    for (int i = 0; i < slices; ++i) {
      const int a = j * (slices + 1) + i + 1, b = a + slices + 1;
      out << fmt::format("f {} {} {}\nf {} {} {}\n", a, b, a + 1, a + 1, b, b + 1);
    }
  return path.string();
}

std::string room_scene(int width, int height, int bounces, int paths) {
  return fmt::format(R"(format = 1
[sensor]
resolution = [{}, {}]
fov_deg = 70.0
[sampling]
bounces = {}
indirect_samples = {}
[camera]
position = [0.0, 1.4, 2.0]
look_at = [0.0, 1.0, -0.5]
[[object]]
name = "room"
shape = "box"
size = [4.0, 3.0, 5.0]
position = [0.0, 1.5, 0.0]
nir_reflectivity = 0.7
[[object]]
name = "blob"
file = "{}"
position = [0.0, 1.0, -0.8]
nir_reflectivity = 0.5
)",
                     width, height, bounces, paths, write_blob(100000));
}

struct Counts {
  uint64_t camera = 0, indirect = 0, shadow = 0;
  uint64_t total() const { return camera + indirect + shadow; }
};

Counts counts_of(const Simulator& sim) {
  const auto c = dynamic_cast<const EmbreeRenderer&>(sim.renderer()).ray_counts();
  return {c.camera, c.indirect, c.shadow};
}

// The bare loop: camera rays in 16-wide packets over the image, repeated until `quota.camera`
// rays are cast; from each hit, its share of single bounce rays (cosine about the normal)
// and single shadow rays (towards the light at the lens, from the bounce hits).
Counts bare_loop(RTCScene scene, const Simulator& sim, const Counts& quota) {
  const Intrinsics& k = sim.intrinsics();
  const Pose camera = sim.camera_pose(0.0);
  const Eigen::Matrix3f rotation = camera.orientation.toRotationMatrix().cast<float>();
  const Eigen::Vector3f centre = camera.position.cast<float>();
  const int pixels = k.width * k.height;
  const int images = int((quota.camera + pixels - 1) / pixels);
  const double indirect_per_hit = double(quota.indirect) / double(quota.camera);
  const double shadow_per_indirect = double(quota.shadow) / std::max<double>(1.0, double(quota.indirect));
  std::atomic<uint64_t> cast_camera{0}, cast_indirect{0}, cast_shadow{0};
  const int packets_per_image = (pixels + 15) / 16;
  tbb::parallel_for(tbb::blocked_range<int>(0, images * packets_per_image), [&](const tbb::blocked_range<int>& r) {
    set_tracing_float_mode();
    RTCIntersectContext coherent, incoherent;
    rtcInitIntersectContext(&coherent);
    coherent.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    rtcInitIntersectContext(&incoherent);
    uint64_t n_camera = 0, n_indirect = 0, n_shadow = 0;
    alignas(64) RTCRayHit16 packet;
    alignas(64) int valid[16];
    for (int p = r.begin(); p != r.end(); ++p) {
      const int first = (p % packets_per_image) * 16;
      for (int lane = 0; lane < 16; ++lane) {
        const int i = std::min(first + lane, pixels - 1);
        const Eigen::Vector3f d =
            (rotation * Eigen::Vector3f(float((i % k.width - k.cx) / k.fx), -float((i / k.width - k.cy) / k.fy), -1.0f))
                .normalized();
        valid[lane] = first + lane < pixels ? -1 : 0;
        tof::bench::set_ray(packet, lane, centre.x(), centre.y(), centre.z(), d.x(), d.y(), d.z());
      }
      rtcIntersect16(valid, scene, &coherent, &packet);
      for (int lane = 0; lane < 16; ++lane) {
        if (!valid[lane]) continue;
        ++n_camera;
        if (packet.hit.geomID[lane] == RTC_INVALID_GEOMETRY_ID) continue;
        const uint64_t sample = uint64_t(p) * 16 + uint64_t(lane);
        const int bounces = int(std::floor((sample + 1) * indirect_per_hit) - std::floor(sample * indirect_per_hit));
        const Eigen::Vector3f d(packet.ray.dir_x[lane], packet.ray.dir_y[lane], packet.ray.dir_z[lane]);
        Eigen::Vector3f point = centre + packet.ray.tfar[lane] * d;
        Eigen::Vector3f normal =
            Eigen::Vector3f(packet.hit.Ng_x[lane], packet.hit.Ng_y[lane], packet.hit.Ng_z[lane]).normalized();
        if (normal.dot(d) > 0) normal = -normal;
        for (int b = 0; b < bounces; ++b) {
          const float u0 = float(random_uniform(1, sample, uint64_t(b), 0)),
                      u1 = float(random_uniform(1, sample, uint64_t(b), 1));
          const float radius = std::sqrt(u0), phi = float(2 * M_PI) * u1;
          const Eigen::Vector3f t = normal.unitOrthogonal(), s = normal.cross(t);
          const Eigen::Vector3f w =
              (radius * std::cos(phi) * t + radius * std::sin(phi) * s + std::sqrt(1 - u0) * normal).normalized();
          RTCRayHit rh;
          const Eigen::Vector3f o = point + 1e-4f * normal;
          rh.ray.org_x = o.x(), rh.ray.org_y = o.y(), rh.ray.org_z = o.z();
          rh.ray.dir_x = w.x(), rh.ray.dir_y = w.y(), rh.ray.dir_z = w.z();
          rh.ray.tnear = 0.0f;
          rh.ray.tfar = std::numeric_limits<float>::infinity();
          rh.ray.mask = 0xFFFFFFFF;
          rh.ray.time = 0.0f;
          rh.ray.flags = 0;
          rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
          rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
          rtcIntersect1(scene, &incoherent, &rh);
          ++n_indirect;
          if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) continue;
          const uint64_t at = sample * 64 + uint64_t(b);
          const int shadows = int(std::floor((at + 1) * shadow_per_indirect) - std::floor(at * shadow_per_indirect));
          const Eigen::Vector3f hit = o + rh.ray.tfar * w;
          for (int s_i = 0; s_i < shadows; ++s_i) {
            const Eigen::Vector3f to = centre - hit;
            const float dist = to.norm();
            RTCRay ray;
            const Eigen::Vector3f so = hit - 1e-4f * w;
            ray.org_x = so.x(), ray.org_y = so.y(), ray.org_z = so.z();
            ray.dir_x = to.x() / dist, ray.dir_y = to.y() / dist, ray.dir_z = to.z() / dist;
            ray.tnear = 0.0f;
            ray.tfar = dist * (1 - 1e-4f);
            ray.mask = 0xFFFFFFFF;
            ray.time = 0.0f;
            ray.flags = 0;
            rtcOccluded1(scene, &incoherent, &ray);
            ++n_shadow;
          }
        }
      }
    }
    cast_camera += n_camera, cast_indirect += n_indirect, cast_shadow += n_shadow;
  });
  return {cast_camera.load(), cast_indirect.load(), cast_shadow.load()};
}

void MultipathVsBare(benchmark::State& state) {
  Simulator sim(parse_scene_text(room_scene(176, 144, 2, 4), "room.toml"), 1);
  RTCScene scene = static_cast<RTCScene>(EmbreeRenderer::embree_scene(*sim.renderer().pose(0.0)));
  sim.render(0);  // warm: first-touch of the buffers
  double frame_s = 0, bare_s = 0;
  Counts frame_rays, bare_rays;
  for (auto _ : state) {
    const Counts before = counts_of(sim);
    auto t0 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(sim.render(0));
    auto t1 = std::chrono::steady_clock::now();
    const Counts after = counts_of(sim);
    const Counts quota{after.camera - before.camera, after.indirect - before.indirect, after.shadow - before.shadow};
    const Counts bare = bare_loop(scene, sim, quota);
    auto t2 = std::chrono::steady_clock::now();
    frame_s += std::chrono::duration<double>(t1 - t0).count();
    bare_s += std::chrono::duration<double>(t2 - t1).count();
    frame_rays = quota;
    bare_rays = bare;
  }
  const double frames = double(state.iterations());
  state.counters["frame_ms"] = 1e3 * frame_s / frames;
  state.counters["bare_ms"] = 1e3 * bare_s / frames;
  state.counters["camera_rays"] = double(frame_rays.camera);
  state.counters["bounce_rays"] = double(frame_rays.indirect);
  state.counters["shadow_rays"] = double(frame_rays.shadow);
  state.counters["bare_rays"] = double(bare_rays.total());
  state.counters["frame_Mrays_s"] = double(frame_rays.total()) * frames / frame_s / 1e6;
  state.counters["bare_Mrays_s"] = double(bare_rays.total()) * frames / bare_s / 1e6;
  state.counters["ratio"] = (double(frame_rays.total()) / frame_s) / (double(bare_rays.total()) / bare_s);
}
BENCHMARK(MultipathVsBare)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(3.0);

void FramesPerSecond(benchmark::State& state) {
  const int width = int(state.range(0)), height = width == 176 ? 144 : 480;
  Simulator sim(parse_scene_text(room_scene(width, height, int(state.range(1)), int(state.range(2))), "room.toml"), 1);
  sim.render(0);
  for (auto _ : state) benchmark::DoNotOptimize(sim.render(0));
  state.counters["frames_s"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(FramesPerSecond)
    ->ArgsProduct({{176, 640}, {1, 2, 4}, {1, 4, 16}})
    ->ArgNames({"width", "bounces", "paths"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
