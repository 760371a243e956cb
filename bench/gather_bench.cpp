// Rays per second of the whole gathering path (ray generation, rtcIntersect16, per-sample
// attributes into the tile buffers) against a bare rtcIntersect16 loop over the same rays,
// tiles and threads, in the same run.
//   ./build/bench/gather_bench
#include <benchmark/benchmark.h>
#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>

#include "bare_rays.h"
#include "tof/render/embree_device.h"
#include "tof/render/embree_renderer.h"
#include "tof/import/scene.h"
#include "tof/sensor/pipeline.h"

namespace {

using namespace tof;

// A bumpy n x n-quad height field 4 m wide, 2 m in front of the camera, filling the view.
// ("hit" reports the fraction of rays that hit it: Embree's triangle test is not
// watertight, so a ray through a shared vertex can slip through.)
std::shared_ptr<Mesh> height_field(int quads) {
  auto m = std::make_shared<Mesh>();
  const int n = quads + 1;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      float x = -2 + 4.0f * i / quads, y = -2 + 4.0f * j / quads;
      m->positions.push_back({x, y, 0.02f * std::sin(40 * x) * std::cos(37 * y)});
    }
  for (int j = 0; j < quads; ++j)
    for (int i = 0; i < quads; ++i) {
      uint32_t a = j * n + i, b = a + 1, c = a + n + 1, d = a + n;
      m->triangles.push_back({a, b, c});
      m->triangles.push_back({a, c, d});
    }
  m->materials = {Material{"default"}};
  m->triangle_material.assign(m->triangles.size(), 0);
  m->triangle_reflectivity.assign(m->triangles.size(), 0.8f);
  return m;
}

// Lane k of a packet: a ray from the origin along (dx, dy, dz), unbounded, at `time`.
void set_primary_ray(RTCRayHit16& packet, int k, float dx, float dy, float dz, float time = 0.0f) {
  tof::bench::set_ray(packet, k, 0.0f, 0.0f, 0.0f, dx, dy, dz, time);
}

struct Setup {
  Scene scene;
  std::unique_ptr<EmbreeRenderer> renderer;
  Intrinsics k;
  std::unique_ptr<Lens> lens;
  SamplePattern pattern;
  View view;

  Setup(int quads, int width, int height, int spatial) {
    SceneObject o;
    o.name = "field";
    auto model = std::make_shared<Model>();
    model->static_mesh = std::move(*height_field(quads));
    o.model = model;
    Pose pose;
    pose.position = Eigen::Vector3d(0, 0, -2);
    o.track = PoseTrack(pose);
    scene.objects.push_back(o);
    renderer = std::make_unique<EmbreeRenderer>(scene);
    SensorDesc sensor;
    sensor.width = width;
    sensor.height = height;
    k = Intrinsics::from_sensor(sensor);
    lens = std::make_unique<Lens>(k, LensOptions{});
    SamplingDesc sampling;
    sampling.spatial = spatial;
    pattern = SamplePattern::from_scene(sampling, sensor);
    view.lens = lens.get();
    view.pattern = &pattern;
    view.lights = {LightPlacement{}};
    view.scene = renderer->pose(0.0);
  }
  double rays() const { return double(k.width) * k.height * pattern.count(); }
};

// 100k: 224 x 224 quads = 100,352 triangles; 1M: 708 x 708 = 1,002,528.
int quads_for(int64_t thousand_triangles) { return thousand_triangles == 100 ? 224 : 708; }

// Every per-sample value (BM_Gather), or only those the default PMD pipeline's sample stages
// read (BM_GatherPmdValues: distance, reflectivity, the illuminator's distance, cosine and
// visibility), which is what `tofsim render` asks for.
void gather_benchmark(benchmark::State& state, SampleFields fields) {
  Setup s(quads_for(state.range(0)), int(state.range(1)), int(state.range(2)), int(state.range(3)));
  s.view.fields = fields;
  std::atomic<int64_t> hits{0};
  for (auto _ : state) {
    gather_image(*s.renderer, s.view, [&](const Tile&, const SampleBuffer& b) {
      int64_t n = 0;
      for (int i = 0; i < b.count; ++i) n += b.hit[i];
      hits += n;
    });
  }
  state.counters["rays/s"] = benchmark::Counter(s.rays(), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["hit"] = double(hits.load()) / (s.rays() * double(state.iterations()));
}

void BM_Gather(benchmark::State& state) { gather_benchmark(state, SampleFields::all()); }

// What the default pipeline's sample stages read, asked of the pipeline itself.
SampleFields pmd_fields() {
  static const SampleFields fields = Pipeline(SceneDesc{}, StageRegistry::global()).sample_fields();
  return fields;
}

void BM_GatherPmdValues(benchmark::State& state) { gather_benchmark(state, pmd_fields()); }

// The same rays, precomputed in the same tile order, through rtcIntersect16 and nothing else.
void BM_BareIntersect16(benchmark::State& state) {
  Setup s(quads_for(state.range(0)), int(state.range(1)), int(state.range(2)), int(state.range(3)));
  const int tile_px = std::clamp(int(std::lround(16.0 / std::sqrt(double(s.pattern.count())))), 4, 16);
  const int w = s.k.width, h = s.k.height, per_pixel = s.pattern.count();
  const int tiles_x = (w + tile_px - 1) / tile_px, tiles_y = (h + tile_px - 1) / tile_px;
  struct Ray {
    float dx, dy, dz;
  };
  std::vector<std::vector<Ray>> tiles(size_t(tiles_x) * tiles_y);
  for (int ty = 0; ty < tiles_y; ++ty)
    for (int tx = 0; tx < tiles_x; ++tx)
      for (int v = ty * tile_px; v < std::min(h, (ty + 1) * tile_px); ++v)
        for (int u = tx * tile_px; u < std::min(w, (tx + 1) * tile_px); ++u)
          for (int i = 0; i < per_pixel; ++i) {
            Eigen::Vector3f d(float((u + s.pattern[i].du - s.k.cx) / s.k.fx),
                              float(-(v + s.pattern[i].dv - s.k.cy) / s.k.fy), -1.0f);
            d.normalize();
            tiles[size_t(ty) * tiles_x + tx].push_back({d.x(), d.y(), d.z()});
          }
  RTCScene scene = static_cast<RTCScene>(EmbreeRenderer::embree_scene(*s.view.scene));
  std::atomic<int64_t> hits{0};
  for (auto _ : state) {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, tiles.size()), [&](const tbb::blocked_range<size_t>& r) {
      set_tracing_float_mode();
      RTCIntersectContext context;
      rtcInitIntersectContext(&context);
      context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
      alignas(64) RTCRayHit16 packet;
      alignas(64) int valid[16];
      int64_t n_hits = 0;
      for (size_t t = r.begin(); t != r.end(); ++t) {
        const auto& rays = tiles[t];
        for (size_t first = 0; first < rays.size(); first += 16) {
          for (int k = 0; k < 16; ++k) {
            valid[k] = first + k < rays.size() ? -1 : 0;
            if (!valid[k]) continue;
            const Ray& ray = rays[first + k];
            set_primary_ray(packet, k, ray.dx, ray.dy, ray.dz);
          }
          rtcIntersect16(valid, scene, &context, &packet);
          for (int k = 0; k < 16; ++k) n_hits += valid[k] && packet.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID;
        }
      }
      hits += n_hits;
    });
  }
  state.counters["rays/s"] = benchmark::Counter(s.rays(), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["hit"] = double(hits.load()) / (s.rays() * double(state.iterations()));
}

// A PMD frame: four phase images, each gathered on its own (the schedule renders each phase
// image at its own time), 176 x 144, one sample, the 100k mesh, the values the default
// pipeline reads. Reported as frames/s.
void BM_PmdFrame176x144(benchmark::State& state) {
  Setup s(quads_for(100), 176, 144, 1);
  s.view.fields = pmd_fields();
  std::atomic<int64_t> hits{0};
  for (auto _ : state)
    for (int phase = 0; phase < 4; ++phase)
      gather_image(*s.renderer, s.view, [&](const Tile&, const SampleBuffer& b) { hits += b.count; });
  state.counters["frames/s"] = benchmark::Counter(1.0, benchmark::Counter::kIsIterationInvariantRate);
}

// Temporal samples of a moving object: a new instances-only top level per time sample
// (what tofsim does) against Embree's motion blur (an instance with two time steps and a
// time per ray), both tracing 176 x 144 x `temporal` bare rays on the 100k mesh.
struct MotionSetup {
  RTCScene mesh = nullptr;
  std::vector<Eigen::Vector3f> dirs;
  MotionSetup() {
    auto field = height_field(224);
    RTCDevice device = embree_device();
    RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    std::memcpy(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 12, field->positions.size()),
                field->positions.data(), field->positions.size() * 12);
    std::memcpy(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 12, field->triangles.size()),
                field->triangles.data(), field->triangles.size() * 12);
    rtcCommitGeometry(g);
    mesh = rtcNewScene(device);
    rtcAttachGeometry(mesh, g);
    rtcReleaseGeometry(g);
    rtcCommitScene(mesh);
    SensorDesc sensor;
    Intrinsics k = Intrinsics::from_sensor(sensor);
    for (int v = 0; v < k.height; ++v)
      for (int u = 0; u < k.width; ++u)
        dirs.push_back(Eigen::Vector3f(float((u - k.cx) / k.fx), float(-(v - k.cy) / k.fy), -1.0f).normalized());
  }
  ~MotionSetup() { rtcReleaseScene(mesh); }
  // Object at x = 0.1 t, 2 m in front.
  static Eigen::Matrix<float, 3, 4> transform_at(double t) {
    Eigen::Matrix<float, 3, 4> m = Eigen::Matrix<float, 3, 4>::Identity();
    m(0, 3) = float(0.1 * t);
    m(2, 3) = -2.0f;
    return m;
  }
  int64_t trace(RTCScene top, float time) const {
    std::atomic<int64_t> hits{0};
    tbb::parallel_for(tbb::blocked_range<size_t>(0, dirs.size(), 256), [&](const tbb::blocked_range<size_t>& r) {
      set_tracing_float_mode();
      RTCIntersectContext context;
      rtcInitIntersectContext(&context);
      context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
      alignas(64) RTCRayHit16 packet;
      alignas(64) int valid[16];
      int64_t n = 0;
      for (size_t first = r.begin(); first < r.end(); first += 16) {
        for (int k = 0; k < 16; ++k) {
          valid[k] = first + k < r.end() ? -1 : 0;
          const Eigen::Vector3f& d = dirs[std::min(first + k, dirs.size() - 1)];
          set_primary_ray(packet, k, d.x(), d.y(), d.z(), time);
        }
        rtcIntersect16(valid, top, &context, &packet);
        for (int k = 0; k < 16; ++k) n += valid[k] && packet.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID;
      }
      hits += n;
    });
    return hits;
  }
};

void BM_TemporalInstanceUpdates(benchmark::State& state) {
  MotionSetup s;
  const int temporal = int(state.range(0));
  RTCDevice device = embree_device();
  for (auto _ : state)
    for (int j = 0; j < temporal; ++j) {
      RTCScene top = rtcNewScene(device);
      RTCGeometry inst = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_INSTANCE);
      rtcSetGeometryInstancedScene(inst, s.mesh);
      auto m = MotionSetup::transform_at((j + 0.5) / temporal);
      rtcSetGeometryTransform(inst, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, m.data());
      rtcCommitGeometry(inst);
      rtcAttachGeometry(top, inst);
      rtcReleaseGeometry(inst);
      rtcCommitScene(top);
      benchmark::DoNotOptimize(s.trace(top, 0.0f));
      rtcReleaseScene(top);
    }
  state.counters["rays/s"] =
      benchmark::Counter(double(s.dirs.size()) * temporal, benchmark::Counter::kIsIterationInvariantRate);
}

void BM_TemporalMotionBlur(benchmark::State& state) {
  MotionSetup s;
  const int temporal = int(state.range(0));
  RTCDevice device = embree_device();
  for (auto _ : state) {
    RTCScene top = rtcNewScene(device);
    RTCGeometry inst = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_INSTANCE);
    rtcSetGeometryInstancedScene(inst, s.mesh);
    rtcSetGeometryTimeStepCount(inst, 2);
    auto m0 = MotionSetup::transform_at(0.0), m1 = MotionSetup::transform_at(1.0);
    rtcSetGeometryTransform(inst, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, m0.data());
    rtcSetGeometryTransform(inst, 1, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, m1.data());
    rtcCommitGeometry(inst);
    rtcAttachGeometry(top, inst);
    rtcReleaseGeometry(inst);
    rtcCommitScene(top);
    for (int j = 0; j < temporal; ++j) benchmark::DoNotOptimize(s.trace(top, float((j + 0.5) / temporal)));
    rtcReleaseScene(top);
  }
  state.counters["rays/s"] =
      benchmark::Counter(double(s.dirs.size()) * temporal, benchmark::Counter::kIsIterationInvariantRate);
}

void arguments(benchmark::internal::Benchmark* b) {
  for (int mesh : {100, 1000})
    for (auto [w, h] : {std::pair{176, 144}, {320, 240}, {640, 480}})
      for (int spatial : {1, 3}) b->Args({mesh, w, h, spatial});
  b->ArgNames({"ktri", "w", "h", "spatial"})->Unit(benchmark::kMillisecond)->UseRealTime();
}

}  // namespace

BENCHMARK(BM_BareIntersect16)->Apply(arguments);
BENCHMARK(BM_Gather)->Apply(arguments);
BENCHMARK(BM_GatherPmdValues)->Apply(arguments);
BENCHMARK(BM_PmdFrame176x144)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_TemporalInstanceUpdates)->Arg(1)->Arg(4)->Arg(16)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_TemporalMotionBlur)->Arg(1)->Arg(4)->Arg(16)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_MAIN();
