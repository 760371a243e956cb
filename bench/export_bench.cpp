// Export is never the bottleneck: frames/s of rendering alone against rendering with every
// channel written (npy, or every format) by the background writers, 640 x 480 with 1 and 9
// samples per pixel, the bundled example scene, into a folder under /tmp.
//   ./build/bench/export_bench
#include <benchmark/benchmark.h>

#include <filesystem>
#include <map>
#include <memory>

#include "tof/io/background_writer.h"
#include "tof/io/output.h"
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

// Render and hand every frame to two writer threads behind a queue of two frames (what
// `tofsim render` does); an iteration ends when the last file is on disk.
void render_and_export(benchmark::State& state, const std::vector<std::string>& formats) {
  tof::Simulator& sim = simulator(int(state.range(0)));
  const std::string root = std::filesystem::temp_directory_path() / "tofsim_export_bench";
  std::filesystem::remove_all(root);
  const std::vector<std::string> channels = sim.available_channels();
  tof::OutputDirectory out(sim.export_context(root, channels), formats);
  out.prepare();
  for (auto _ : state) {
    tof::BackgroundWriter writer([&](const tof::Frame& frame) { out.write_frame(frame); }, 2, 2);
    for (int f = 0; f < kFramesPerIteration; ++f) writer.push(sim.render(f));
    writer.finish();
  }
  state.counters["frames/s"] = benchmark::Counter(kFramesPerIteration, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["channels"] = double(channels.size());
  std::filesystem::remove_all(root);
}

void BM_RenderAndExportNpy(benchmark::State& state) { render_and_export(state, {"npy"}); }
void BM_RenderAndExportEveryFormat(benchmark::State& state) {
  render_and_export(state, {"npy", "exr", "png16", "ply", "preview"});
}

}  // namespace

BENCHMARK(BM_RenderOnly)->ArgName("spatial")->Arg(1)->Arg(3)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RenderAndExportNpy)->ArgName("spatial")->Arg(1)->Arg(3)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RenderAndExportEveryFormat)
    ->ArgName("spatial")
    ->Arg(1)
    ->Arg(3)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_MAIN();
