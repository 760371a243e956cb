// Export is never the bottleneck: frames/s of rendering alone against rendering with every
// channel written (npy, npz, EXR with its options, or every format) by the render job's
// background writers, 640 x 480 with 1 and 9 samples per pixel, the bundled example scene,
// into a folder under /tmp; MB/frame is what the files take.
//   ./build/bench/export_bench
#include <benchmark/benchmark.h>

#include <filesystem>
#include <map>
#include <memory>

#include "tof/render_job.h"
#include "tof/simulator.h"

namespace {

constexpr int kFramesPerIteration = 8;

// The example scene at 640 x 480 with spatial x spatial samples per pixel.
tof::Simulator& simulator(int spatial) {
  static std::map<int, std::unique_ptr<tof::Simulator>> sims;
  auto& sim = sims[spatial];
  if (!sim)
    sim = std::make_unique<tof::Simulator>(
        tof::parse_scene_file(
            std::string(TOF_SOURCE_DIR) + "/examples/default/scene.toml",
            {tof::parse_override("sensor.resolution=[640, 480]"), tof::parse_override("sequence.frames=8"),
             tof::parse_override("sampling.spatial=" + std::to_string(spatial))}),
        1);
  return *sim;
}

void BM_RenderOnly(benchmark::State& state) {
  tof::Simulator& sim = simulator(int(state.range(0)));
  for (auto _ : state)
    for (int f = 0; f < kFramesPerIteration; ++f) benchmark::DoNotOptimize(sim.render(f));
  state.counters["frames/s"] = benchmark::Counter(kFramesPerIteration, benchmark::Counter::kIsIterationInvariantRate);
}

// Render and write through the library's render job (what `tofsim render` and Python's
// write_frames run): two writer threads behind a queue of two frames; an iteration ends when
// the last file is on disk. Each iteration claims the folder and writes meta.json again.
void render_and_export(benchmark::State& state, const std::vector<std::string>& formats,
                       const std::vector<std::string>& format_options = {}) {
  tof::Simulator& sim = simulator(int(state.range(0)));
  const std::string root = std::filesystem::temp_directory_path() / "tofsim_export_bench";
  std::filesystem::remove_all(root);
  tof::RenderJob job;
  job.output = root;
  job.channels = sim.available_channels();
  job.formats = formats;
  job.format_options = format_options;
  for (int f = 0; f < kFramesPerIteration; ++f) job.frames.push_back(f);
  for (auto _ : state) tof::run_render_job(sim, job);
  state.counters["frames/s"] = benchmark::Counter(kFramesPerIteration, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["channels"] = double(job.channels.size());
  uint64_t bytes = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(root))
    if (entry.is_regular_file() && entry.path().filename() != "meta.json") bytes += entry.file_size();
  state.counters["MB/frame"] = double(bytes) / 1e6 / kFramesPerIteration;
  std::filesystem::remove_all(root);
}

void BM_RenderAndExportNpy(benchmark::State& state) { render_and_export(state, {"npy"}); }
void BM_RenderAndExportNpz(benchmark::State& state) { render_and_export(state, {"npz"}); }
void BM_RenderAndExportNpz6(benchmark::State& state) { render_and_export(state, {"npz"}, {"npz.compression_level=6"}); }
void BM_RenderAndExportExr(benchmark::State& state) { render_and_export(state, {"exr"}); }
void BM_RenderAndExportExrHalf(benchmark::State& state) { render_and_export(state, {"exr"}, {"exr.pixel_type=half"}); }
void BM_RenderAndExportExrHalfPiz(benchmark::State& state) {
  render_and_export(state, {"exr"}, {"exr.pixel_type=half", "exr.compression=piz"});
}
void BM_RenderAndExportEveryFormat(benchmark::State& state) {
  render_and_export(state, {"npy", "npz", "exr", "png16", "ply", "preview"});
}

}  // namespace

BENCHMARK(BM_RenderOnly)->ArgName("spatial")->Arg(1)->Arg(3)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RenderAndExportNpy)->ArgName("spatial")->Arg(1)->Arg(3)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RenderAndExportNpz)->ArgName("spatial")->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RenderAndExportNpz6)->ArgName("spatial")->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RenderAndExportExr)->ArgName("spatial")->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RenderAndExportExrHalf)->ArgName("spatial")->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RenderAndExportExrHalfPiz)->ArgName("spatial")->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RenderAndExportEveryFormat)
    ->ArgName("spatial")
    ->Arg(1)
    ->Arg(3)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_MAIN();
