// Whole frames at VGA against a bare Embree loop, in one run: a 640 x 480, 1 sample per pixel,
// 4-phase frame of a 100k-triangle height field, rendered and its default channels written as
// npy the way `tofsim render` does (two background writers behind a queue of two frames), for
// a frame in which nothing moves and one with a moving object; the bare loop casts only the
// camera rays of one image in 16-wide packets, no shading. Rows without writing, the old way
// of tracing a still frame (each exposure and the ground truth apart), the writing alone through
// tofsim's writers, and the bare write (the same npy bytes with plain write + rename, one file
// per channel and frame: the floor the file system sets) say where the time goes, and the
// still frame rendered with only the first N stages of the default pipeline what each stage
// adds. The rows that write replace the last iteration's files, and with new_files:1 (the still
// frame and the bare write) write new ones each iteration (the last ones removed untimed).
//   ./build/bench/frame_bench
#include <benchmark/benchmark.h>
#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <fcntl.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <memory>

#include "bare_rays.h"
#include "grid_model.h"
#include "tof/io/background_writer.h"
#include "tof/core/npy.h"
#include "tof/io/output.h"
#include "tof/render/embree_device.h"
#include "tof/render/embree_renderer.h"
#include "tof/render_job.h"
#include "tof/sensor/pipeline.h"
#include "tof/simulator.h"

namespace {

namespace fs = std::filesystem;
constexpr int kFrames = 8;  // per iteration

const fs::path& work_dir() {
  static const fs::path dir = [] {
    fs::path d = fs::temp_directory_path() / "tofsim_frame_bench";
    fs::remove_all(d);
    fs::create_directories(d);
    return d;
  }();
  return dir;
}

// A bumpy 224 x 224-quad height field (100,352 triangles) 4 m wide, as a binary PLY.
void write_height_field(const fs::path& path) {
  const int quads = 224;
  tof_bench::write_height_field_ply(path.string(), quads, [&](int i, int j) {
    const float x = -2 + 4.0f * i / quads, y = -2 + 4.0f * j / quads;
    return std::array<float, 3>{x, y, 0.02f * std::sin(40 * x) * std::cos(37 * y)};
  });
}

// The first `stages` stages of the default pipeline (tof::default_stage_names) as a scene's own
// [[pipeline]] tables (0: the ground truth only); -1: the default pipeline itself.
std::string pipeline_tables(int stages) {
  std::string tables;
  for (int i = 0; i < stages; ++i)
    tables += "[[pipeline]]\nstage = \"" + tof::default_stage_names()[size_t(i)] + "\"\n";
  return tables;
}

// The scene: the height field 2 m in front filling the 60-degree view; `moving`: it slides
// sideways (keys), so every phase image is traced at its own time. `stages`: see pipeline_tables.
tof::Simulator& simulator(bool moving, int stages = -1) {
  static std::map<std::pair<bool, int>, std::unique_ptr<tof::Simulator>> sims;
  auto& sim = sims[{moving, stages}];
  if (!sim) {
    const fs::path mesh = work_dir() / "field.ply";
    if (!fs::exists(mesh)) write_height_field(mesh);
    std::string scene = std::string(stages >= 0 ? "default_pipeline = false\n" : "") +
                        "format = 1\n[sensor]\nresolution = [640, 480]\nfov_deg = 60.0\n[sequence]\nframes = " +
                        std::to_string(kFrames) + "\n" + pipeline_tables(stages) +
                        "\n[[object]]\nname = \"field\"\nfile = \"field.ply\"\nposition = [0.0, 0.0, -2.0]\n";
    if (moving)
      scene +=
          "keys = [ { time_s = 0.0, position = [0.0, 0.0, -2.0] }, { time_s = 10.0, position = [1.0, 0.0, -2.0] } ]\n";
    const fs::path file = work_dir() / ((moving ? "moving" : "still") + std::to_string(stages) + ".toml");
    std::ofstream(file) << scene;
    sim = std::make_unique<tof::Simulator>(tof::parse_scene_file(file.string()), 1);
  }
  return *sim;
}

void count_frames(benchmark::State& state) {
  state.counters["frames/s"] = benchmark::Counter(kFrames, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["ms/frame"] =
      benchmark::Counter(kFrames * 1e-3, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

// Rendering and writing the default channels as npy through the render job `tofsim render`
// runs (folder claim, meta.json, background writers).
// `new_files`: into a new folder each iteration (the last one's removed untimed), as a new
// dataset is written; else over the last iteration's files, which adds the kernel's freeing of
// their pages but has their writeback to disk under way, as a long run has.
void render_and_write(benchmark::State& state, bool moving, bool apart, bool new_files) {
  tof::Simulator& sim = simulator(moving);
  sim.set_trace_each_exposure(apart);
  tof::RenderJob job;
  job.output = (work_dir() / "out").string();
  for (int f = 0; f < kFrames; ++f) job.frames.push_back(f);
  fs::remove_all(job.output);
  for (auto _ : state) {
    if (new_files) {
      state.PauseTiming();
      fs::remove_all(job.output);
      state.ResumeTiming();
    }
    tof::run_render_job(sim, job);
  }
  sim.set_trace_each_exposure(false);
  count_frames(state);
}

void BM_StillFrameWritten(benchmark::State& state) { render_and_write(state, false, false, state.range(0) != 0); }
void BM_StillFrameWrittenTracedApart(benchmark::State& state) { render_and_write(state, false, true, false); }
void BM_MovingFrameWritten(benchmark::State& state) { render_and_write(state, true, false, false); }

void render_only(benchmark::State& state, tof::Simulator& sim) {
  for (auto _ : state)
    for (int f = 0; f < kFrames; ++f) benchmark::DoNotOptimize(sim.render(f));
  count_frames(state);
}

void BM_StillFrameRendered(benchmark::State& state) { render_only(state, simulator(false)); }

// A still frame rendered with only the first `stages` stages of the default pipeline
// (pipeline_tables): the gathering and ground truth alone, then what each stage adds.
void BM_StillFramePipelinePrefix(benchmark::State& state) { render_only(state, simulator(false, int(state.range(0)))); }
void BM_MovingFrameRendered(benchmark::State& state) { render_only(state, simulator(true)); }

// The writing alone: the same frames' default channels, rendered beforehand.
void BM_WriteOnly(benchmark::State& state) {
  tof::Simulator& sim = simulator(false);
  std::vector<tof::Frame> frames;
  for (int f = 0; f < kFrames; ++f) frames.push_back(sim.render(f));
  const std::string root = (work_dir() / "out_write").string();
  tof::OutputDirectory out(sim.export_context(root, sim.default_channels()), {"npy"});
  fs::remove_all(root);
  out.prepare();
  for (auto _ : state) {
    tof::BackgroundWriter writer([&](const tof::Frame& frame) { out.write_frame(frame); }, 2, 2);
    for (const tof::Frame& f : frames) writer.push(tof::Frame(f));
    writer.finish();
  }
  count_frames(state);
}

// The floor of writing: the default channels' npy bytes of the same frames, encoded beforehand,
// each written to a temporary file with plain write(2) and renamed into place, on the same
// threads (a file per task), nothing else.
void BM_BareWrite(benchmark::State& state) {
  tof::Simulator& sim = simulator(false);
  std::vector<std::string> files;
  for (int f = 0; f < kFrames; ++f) {
    const tof::Frame frame = sim.render(f);
    for (const std::string& name : sim.default_channels())
      if (auto c = frame.channels.find(name); c != frame.channels.end()) files.push_back(tof::encode_npy(c->second));
  }
  const fs::path root = work_dir() / "out_bare";
  size_t bytes = 0;
  for (const std::string& f : files) bytes += f.size();
  fs::remove_all(root);
  fs::create_directories(root);
  for (auto _ : state) {
    if (state.range(0) != 0) {  // new files each time, as for BM_StillFrameWritten/new_files:1
      state.PauseTiming();
      fs::remove_all(root);
      fs::create_directories(root);
      state.ResumeTiming();
    }
    tbb::parallel_for(size_t(0), files.size(), [&](size_t i) {
      const std::string path = (root / std::to_string(i)).string(), temporary = path + ".tmp";
      const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (fd < 0) std::abort();
      for (size_t done = 0; done < files[i].size();) {
        const ssize_t n = ::write(fd, files[i].data() + done, files[i].size() - done);
        if (n <= 0) std::abort();
        done += size_t(n);
      }
      ::close(fd);
      if (std::rename(temporary.c_str(), path.c_str()) != 0) std::abort();
    });
  }
  state.counters["MB/frame"] = double(bytes) / kFrames / 1e6;
  count_frames(state);
}

// The camera rays of one 640 x 480 image through rtcIntersect16 and nothing else, in 16 x 16
// pixel tiles on the same threads (`images` of them per "frame", as ms/frame counts).
void BM_BareCameraRays(benchmark::State& state) {
  tof::Simulator& sim = simulator(false);
  const tof::Intrinsics& k = sim.intrinsics();
  const int tile = 16, tiles_x = (k.width + tile - 1) / tile, tiles_y = (k.height + tile - 1) / tile;
  std::vector<std::vector<Eigen::Vector3f>> tiles(size_t(tiles_x) * tiles_y);
  for (int v = 0; v < k.height; ++v)
    for (int u = 0; u < k.width; ++u)
      tiles[size_t(v / tile) * tiles_x + u / tile].push_back(
          Eigen::Vector3f(float((u + 0.5 - k.cx) / k.fx), float(-(v + 0.5 - k.cy) / k.fy), -1.0f).normalized());
  RTCScene scene = static_cast<RTCScene>(tof::EmbreeRenderer::embree_scene(*sim.renderer().pose(0.0)));
  const int images = int(state.range(0));
  for (auto _ : state)
    for (int f = 0; f < kFrames * images; ++f)
      tbb::parallel_for(tbb::blocked_range<size_t>(0, tiles.size()), [&](const tbb::blocked_range<size_t>& r) {
        tof::set_tracing_float_mode();
        RTCIntersectContext context;
        rtcInitIntersectContext(&context);
        context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
        alignas(64) RTCRayHit16 packet;
        alignas(64) int valid[16];
        for (size_t t = r.begin(); t != r.end(); ++t) {
          const auto& rays = tiles[t];
          for (size_t first = 0; first < rays.size(); first += 16) {
            for (int lane = 0; lane < 16; ++lane) {
              valid[lane] = first + lane < rays.size() ? -1 : 0;
              const Eigen::Vector3f& d = rays[std::min(first + lane, rays.size() - 1)];
              tof::bench::set_ray(packet, lane, 0.0f, 0.0f, 0.0f, d.x(), d.y(), d.z());
            }
            rtcIntersect16(valid, scene, &context, &packet);
            benchmark::DoNotOptimize(packet.hit.geomID[0]);
          }
        }
      });
  count_frames(state);
}

}  // namespace

BENCHMARK(BM_BareCameraRays)->Arg(1)->Arg(4)->ArgName("images")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_StillFrameWritten)->Arg(0)->Arg(1)->ArgName("new_files")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_StillFrameWrittenTracedApart)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_StillFrameRendered)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_StillFramePipelinePrefix)
    ->DenseRange(0, int(tof::default_stage_names().size()))
    ->ArgName("stages")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_MovingFrameWritten)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_MovingFrameRendered)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_WriteOnly)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_BareWrite)->Arg(0)->Arg(1)->ArgName("new_files")->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_MAIN();
