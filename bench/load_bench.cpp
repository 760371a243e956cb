// How long a 1M-triangle model takes from file to ready-to-trace (load + Embree commit),
// beside the bare readers (Assimp's import, Coin's parse) on the same files in the same run.
//   ./build/bench/load_bench --benchmark_min_time=1
#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <benchmark/benchmark.h>
#include <Inventor/SoDB.h>
#include <Inventor/SoInput.h>
#include <Inventor/VRMLnodes/SoVRMLGroup.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "grid_model.h"
#include "tof/render/embree_renderer.h"
#include "tof/import/model_loader.h"
#include "tof/import/scene.h"

namespace {

// A height field of n x n quads: 2 n^2 triangles. n = 708 gives 1,002,528.
constexpr int kQuads = 708;

struct Files {
  std::string dir, ply, wrl;
  Files() {
    dir = (std::filesystem::temp_directory_path() / ("tofsim-bench-" + std::to_string(::getpid()))).string();
    std::filesystem::create_directories(dir);
    ply = dir + "/grid.ply";
    wrl = dir + "/grid.wrl";
    const int n = kQuads + 1;
    tof_bench::write_grid_ply(ply, kQuads);
    {
      std::FILE* f = std::fopen(wrl.c_str(), "w");
      std::fprintf(f,
                   "#VRML V2.0 utf8\nShape {\n appearance Appearance { material Material { } }\n"
                   " geometry IndexedFaceSet {\n  coord Coordinate { point [\n");
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i)
          std::fprintf(f, "%g %g %g,\n", i / float(kQuads), j / float(kQuads), tof_bench::grid_height(i, j));
      std::fprintf(f, "] }\n  coordIndex [\n");
      for (int j = 0; j < kQuads; ++j)
        for (int i = 0; i < kQuads; ++i) {
          int a = j * n + i, b = a + 1, c = a + n + 1, d = a + n;
          std::fprintf(f, "%d,%d,%d,-1,%d,%d,%d,-1,\n", a, b, c, a, c, d);
        }
      std::fprintf(f, "] } }\n");
      std::fclose(f);
    }
  }
  ~Files() { std::filesystem::remove_all(dir); }
};

const Files& files() {
  static Files f;
  return f;
}

tof::Scene scene_of(const std::string& path) {
  tof::SceneDesc desc = tof::parse_scene_text("format = 1\n[[object]]\nfile = \"" + path + "\"\n", "bench.toml");
  return tof::build_scene(std::move(desc));
}

size_t ready_to_trace(const std::string& path) {
  tof::Scene scene = scene_of(path);
  tof::EmbreeRenderer renderer(scene);
  benchmark::DoNotOptimize(&renderer);
  return scene.triangle_count();
}

void ReadyToTrace(benchmark::State& state, const std::string& path) {
  size_t triangles = 0;
  for (auto _ : state) triangles = ready_to_trace(path);
  state.counters["triangles"] = double(triangles);
}

void BM_ReadyToTrace_BinaryPly(benchmark::State& state) { ReadyToTrace(state, files().ply); }
void BM_ReadyToTrace_Vrml(benchmark::State& state) { ReadyToTrace(state, files().wrl); }

// The same in this process, without the importer's child process (TOFSIM_IMPORT_ISOLATION=0):
// what isolation costs. (A warm heap favours these rows a little: the process reuses the
// previous iteration's freed memory, which a fresh child cannot.)
template <class Fn>
void not_isolated(benchmark::State& state, Fn&& load) {
  ::setenv("TOFSIM_IMPORT_ISOLATION", "0", 1);
  for (auto _ : state) load();
  ::unsetenv("TOFSIM_IMPORT_ISOLATION");
}
void BM_ReadyToTrace_BinaryPly_NotIsolated(benchmark::State& state) {
  not_isolated(state, [] { benchmark::DoNotOptimize(ready_to_trace(files().ply)); });
}
void BM_ReadyToTrace_Vrml_NotIsolated(benchmark::State& state) {
  not_isolated(state, [] { benchmark::DoNotOptimize(ready_to_trace(files().wrl)); });
}

// Loading alone (reader + conversion to tof::Mesh), without the Embree build.
void BM_LoadOnly_BinaryPly(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(tof::load_model(files().ply));
}
void BM_LoadOnly_Vrml(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(tof::load_model(files().wrl));
}

void BM_LoadOnly_BinaryPly_NotIsolated(benchmark::State& state) {
  not_isolated(state, [] { benchmark::DoNotOptimize(tof::load_model(files().ply)); });
}
void BM_LoadOnly_Vrml_NotIsolated(benchmark::State& state) {
  not_isolated(state, [] { benchmark::DoNotOptimize(tof::load_model(files().wrl)); });
}

// The bare readers, for the ratio: Assimp's import alone, Coin's parse alone.
void BM_AssimpImportOnly_BinaryPly(benchmark::State& state) {
  for (auto _ : state) {
    Assimp::Importer importer;
    const aiScene* s = importer.ReadFile(files().ply, aiProcess_Triangulate);
    benchmark::DoNotOptimize(s);
  }
}

void BM_CoinParseOnly_Vrml(benchmark::State& state) {
  SoDB::init();
  for (auto _ : state) {
    SoInput in;
    in.openFile(files().wrl.c_str());
    SoVRMLGroup* root = SoDB::readAllVRML(&in);
    root->ref();
    root->unref();
  }
}

}  // namespace

BENCHMARK(BM_AssimpImportOnly_BinaryPly)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_LoadOnly_BinaryPly)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_LoadOnly_BinaryPly_NotIsolated)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_ReadyToTrace_BinaryPly)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_ReadyToTrace_BinaryPly_NotIsolated)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_CoinParseOnly_Vrml)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_LoadOnly_Vrml)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_LoadOnly_Vrml_NotIsolated)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_ReadyToTrace_Vrml)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_ReadyToTrace_Vrml_NotIsolated)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK_MAIN();
