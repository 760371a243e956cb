// What the Sensor Simulation Unit adds to gathering: a whole frame (ground truth, 4 phase
// images gathered, the default PMD stages) against the same gathers with nothing consuming
// them (gathering the same per-sample values), on the bundled example scene at 176 x 144 with 9 samples per pixel.
//   ./build/bench/ssu_bench
#include <benchmark/benchmark.h>

#include <atomic>

#include "tof/render/ground_truth.h"
#include "tof/simulator.h"

namespace {

tof::Simulator& simulator() {
  static tof::Simulator sim(tof::parse_scene_file(std::string(TOF_SOURCE_DIR) + "/examples/default/scene.toml",
                                                  {tof::parse_override("sampling.spatial=3")}),
                            1);
  return sim;
}

void BM_GatherOnly(benchmark::State& state) {
  tof::Simulator& sim = simulator();
  std::atomic<int64_t> samples{0};
  for (auto _ : state) {
    const tof::FrameTiming t = sim.timing(0);
    benchmark::DoNotOptimize(tof::render_ground_truth(sim.renderer(), sim.view_at(t.gt_time_s)));
    for (int i = 0; i < int(t.exposures.size()); ++i)
      sim.gather_exposure(
          t, i, [&](const tof::Tile&, const tof::SampleBuffer& b, int) { samples += b.count; }, sim.sample_fields());
  }
}

void BM_FullFrame(benchmark::State& state) {
  tof::Simulator& sim = simulator();
  for (auto _ : state) benchmark::DoNotOptimize(sim.render(0));
}

}  // namespace

BENCHMARK(BM_GatherOnly)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_FullFrame)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_MAIN();
