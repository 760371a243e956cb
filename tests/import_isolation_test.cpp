// The importer's child process: whatever the third-party reader does (crash, abort, hang,
// run out of memory, throw), tofsim gets an InputError naming the file, or Cancelled on a
// stop request; and the meshes come back bit for bit.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <csignal>
#include <cstring>
#include <thread>

#include "../src/import/isolated_import.h"
#include "../src/import/model_serialization.h"
#include "test_util.h"
#include "tof/core/error.h"
#include "tof/core/stop.h"

namespace tof {
namespace {

ImportLimits quick() {
  ImportLimits limits;
  limits.timeout_s = 1.0;
  limits.memory_mb = 512;
  return limits;
}

std::string failure_of(const std::function<Model()>& import, const ImportLimits& limits = quick()) {
  try {
    import_isolated(
        "thing.ply", "Test", import, [] {}, limits);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

Mesh every_member_set() {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0.5f}};
  m.triangles = {{0, 1, 2}, {1, 3, 2}};
  m.normals = {{0, 0, 1}, {0, 0, 1}, {0, 0, 1}, {0, 0.6f, 0.8f}};
  m.triangle_material = {0, 1};
  m.triangle_reflectivity = {0.25f, 0.75f};
  m.materials = {Material{"red", {1, 0, 0}, 0.33f}, Material{"grey", {0.5f, 0.5f, 0.5f}, 0.5f}};
  return m;
}

void expect_same(const Mesh& a, const Mesh& b) {
  auto bytes = [](const auto& v) {
    return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(v[0]));
  };
  EXPECT_EQ(bytes(a.positions), bytes(b.positions));
  EXPECT_EQ(bytes(a.triangles), bytes(b.triangles));
  EXPECT_EQ(bytes(a.normals), bytes(b.normals));
  EXPECT_EQ(a.triangle_material, b.triangle_material);
  EXPECT_EQ(a.triangle_reflectivity, b.triangle_reflectivity);
  ASSERT_EQ(a.materials.size(), b.materials.size());
  for (size_t i = 0; i < a.materials.size(); ++i) {
    EXPECT_EQ(a.materials[i].name, b.materials[i].name);
    EXPECT_EQ(a.materials[i].diffuse_rgb, b.materials[i].diffuse_rgb);
    EXPECT_EQ(a.materials[i].nir_reflectivity, b.materials[i].nir_reflectivity);
  }
}

TEST(ImportIsolation, MeshesComeBackBitForBit) {
  // Big enough for the arrays' huge-page path (several MB), and with parts.
  Model model;
  model.static_mesh = every_member_set();
  for (int i = 0; i < 300000; ++i) {
    model.static_mesh.positions.push_back({float(i), float(i) * 0.5f, -float(i)});
    model.static_mesh.normals.push_back({0, 0, 1});
  }
  model.parts = {every_member_set(), Mesh{}};
  const Model back = import_isolated(
      "big.ply", "Test", [&] { return model; }, [] {}, quick());
  expect_same(model.static_mesh, back.static_mesh);
  ASSERT_EQ(back.parts.size(), 2u);
  expect_same(model.parts[0], back.parts[0]);
  expect_same(model.parts[1], back.parts[1]);
}

TEST(ImportIsolation, DamagedResultsAreRefused) {
  EXPECT_THROW(read_meshes("garbage"), RuntimeError);
  EXPECT_THROW(read_meshes(std::string(64, '\xff')), RuntimeError);
}

TEST(ImportIsolation, ACrashOrAnAbortIsALocatedError) {
  const std::string crash = failure_of([]() -> Model {
    std::raise(SIGSEGV);
    return {};
  });
  // Also in sanitizer builds: the child drops the sanitizer's handlers and dies of the signal.
  EXPECT_EQ(crash,
            "thing.ply: error: the Test reader crashed on this file (SIGSEGV: Segmentation fault); it is "
            "malformed or uses something the reader cannot handle");
  EXPECT_NE(failure_of([]() -> Model { std::abort(); }).find("(SIGABRT: Aborted)"), std::string::npos);
}

TEST(ImportIsolation, AHangStopsAtTheTimeLimit) {
  const auto started = std::chrono::steady_clock::now();
  EXPECT_EQ(failure_of([]() -> Model {
              for (;;) ::pause();
            }),
            "thing.ply: error: reading the file took longer than 1 s (TOFSIM_IMPORT_TIMEOUT_S); it may be malformed "
            "(the Test reader hangs on some damaged files)");
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count(), 5.0);
}

TEST(ImportIsolation, MemoryBeyondTheLimitIsALocatedError) {
  if (sanitized_build()) GTEST_SKIP() << "sanitizers reserve the address space the limit would count";
  ImportLimits limits = quick();
  limits.timeout_s = 60;  // first touches of memory are slow on some virtual machines
  limits.memory_mb = 256;
  const std::string message = failure_of(
      []() -> Model {
        std::vector<std::vector<char>> hog;
        for (;;) hog.emplace_back(16 << 20, 'x');
      },
      limits);
  EXPECT_EQ(message, "thing.ply: error: reading the file needs more than 256 MB of memory (TOFSIM_IMPORT_MEMORY_MB)");
}

TEST(ImportIsolation, TheReadersOwnErrorsKeepTheirLocation) {
  EXPECT_EQ(failure_of([]() -> Model {
              throw InputError(SourceLoc{"thing.ply", 7, 3}, "bad face");
            }),
            "thing.ply:7:3: error: bad face");
  try {
    import_isolated(
        "thing.ply", "Test", []() -> Model { throw std::runtime_error("index out of range"); }, [] {}, quick());
    FAIL();
  } catch (const RuntimeError& e) {
    EXPECT_STREQ(e.what(), "thing.ply: index out of range");
  }
}

TEST(ImportIsolation, TheParentsScreenRunsMeanwhileAndWins) {
  const auto started = std::chrono::steady_clock::now();
  try {
    import_isolated(
        "thing.wrl", "Test",
        []() -> Model {
          for (;;) ::pause();
        },
        [] {
          throw InputError(SourceLoc{"thing.wrl", 2, 5}, "screened");
        },
        quick());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "thing.wrl:2:5: error: screened");
  }
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count(), 0.9);  // no waiting
}

struct StillAnimation final : ModelAnimation {
  std::vector<Eigen::Affine3d> part_frames(double) const override { return {}; }
  std::vector<Eigen::Affine3d> anchor_frames(double) const override { return {}; }
};

// An animated model is read again in this process (its animation cannot cross the pipe): a
// file changed after the child read it is refused, before and after this process reads it.
TEST(ImportIsolation, AnAnimatedModelChangedBetweenItsTwoReadsIsRefused) {
  test::TempDir dir;
  const std::string path = dir.write("moving.gltf", "first version"), texture = dir.write("skin.png", "texels");
  auto animated = [&] {
    Model m;
    m.static_mesh = every_member_set();
    m.animation = std::make_shared<StillAnimation>();
    m.dependencies = {texture};
    return m;
  };
  // Unchanged: the model comes from this process's own read.
  EXPECT_NE(import_isolated(
                path, "Test", animated, [] {}, quick())
                .animation,
            nullptr);
  // Changed while this process reads it (the second import replaces the texture).
  auto changes_while_read = [&] {
    if (!in_import_child()) dir.write("skin.png", "other texels");
    return animated();
  };
  try {
    import_isolated(
        path, "Test", changes_while_read, [] {}, quick());
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("skin.png' changed while the model was being read"), std::string::npos)
        << e.what();
  }
  // Changed between the child's read and this process's (the screen runs meanwhile).
  auto screen_replaces = [&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the child is long done
    dir.write("moving.gltf", "second version");
  };
  try {
    import_isolated(path, "Test", animated, screen_replaces, quick());
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("moving.gltf' changed while the model was being read"), std::string::npos)
        << e.what();
  }
}

TEST(ImportIsolation, AStopRequestCancelsTheWait) {
  ImportLimits limits = quick();
  limits.timeout_s = 60;
  std::thread stopper([] {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    request_stop(SIGINT);
  });
  EXPECT_THROW(import_isolated(
                   "thing.ply", "Test",
                   []() -> Model {
                     for (;;) ::pause();
                   },
                   [] {}, limits),
               Cancelled);
  stopper.join();
  request_stop(0);
}

}  // namespace
}  // namespace tof
