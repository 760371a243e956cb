// The viewer's edit -> new image at 176x144 with a 1M-triangle model, as its worker does it
// (a new Simulator from the edited scene, one frame's taps and pixel stages). The models and
// BVHs of the scene the viewer holds are shared with the edited one, so an edit loads and
// builds nothing; BM_Edit_NothingShared is the same edit with nothing held, i.e. a model load
// and BVH build each time (what every edit cost before).
//   ./build/bench/edit_bench --benchmark_min_time=2
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "grid_model.h"
#include "tof/simulator.h"
#include "tof/viewer/simulation_worker.h"

namespace {

constexpr int kQuads = 708;  // 1,002,528 triangles

struct EditScene {
  std::string dir, path;
  EditScene() {
    dir = (std::filesystem::temp_directory_path() / ("tofsim-edit-bench-" + std::to_string(::getpid()))).string();
    std::filesystem::create_directories(dir);
    tof_bench::write_grid_ply(dir + "/grid.ply", kQuads);
    path = dir + "/scene.toml";
    std::ofstream(path) << R"(format = 1
[sensor]
resolution = [176, 144]
fov_deg = 60.0
[camera]
position = [0.5, 0.5, 1.2]
look_at = [0.5, 0.5, 0.0]
[[object]]
name = "grid"
file = "grid.ply"
nir_reflectivity = 0.5
)";
  }
  ~EditScene() { std::filesystem::remove_all(dir); }
};

const EditScene& scene() {
  static EditScene s;
  return s;
}

// Two values of one key, alternated so that every edit changes the scene.
struct Edit {
  const char* key;
  const char* a;
  const char* b;
};
constexpr Edit kEdits[] = {
    {"object.grid.position", "[0.0, 0.0, 0.0]", "[0.01, 0.0, 0.0]"},
    {"object.grid.nir_reflectivity", "0.5", "0.6"},
    {"sensor.exposure_time_s", "1e-3", "2e-3"},
    {"camera.position", "[0.5, 0.5, 1.2]", "[0.5, 0.5, 1.3]"},
};

tof::SimulationResult wait_for(tof::SimulationWorker& worker, uint64_t id) {
  for (;;) {
    if (auto r = worker.poll(); r && r->request_id == id) return *r;
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
}

// Edit -> image through the viewer's worker, the scene's simulator already held.
void BM_Edit(benchmark::State& state) {
  const Edit& edit = kEdits[state.range(0)];
  tof::SimulationWorker worker;
  tof::SimulationResult shown = wait_for(worker, worker.request({scene().path, {}, 0, 0}));
  if (!shown.error.empty()) state.SkipWithError(shown.error.c_str());
  bool flip = false;
  for (auto _ : state) {
    flip = !flip;
    shown = wait_for(worker, worker.request({scene().path, {{edit.key, flip ? edit.b : edit.a}}, 0, 0}));
    if (!shown.image) state.SkipWithError(shown.error.c_str());
  }
  state.SetLabel(edit.key);
}
BENCHMARK(BM_Edit)->DenseRange(0, 3)->Unit(benchmark::kMillisecond)->UseRealTime();

// The same edit with nothing held between edits: each loads the model and builds its BVH.
void BM_Edit_NothingShared(benchmark::State& state) {
  bool flip = false;
  for (auto _ : state) {
    flip = !flip;
    const tof::Simulator sim(tof::parse_scene_file(scene().path, {{kEdits[0].key, flip ? kEdits[0].b : kEdits[0].a}}));
    tof::Frame taps = sim.gather_taps(0);
    sim.run_pixel_stages(taps);
    benchmark::DoNotOptimize(taps);
  }
  state.SetLabel(kEdits[0].key);
}
BENCHMARK(BM_Edit_NothingShared)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
