// The viewer's simulation worker: frames rendered off the calling thread are those of a
// Simulator called directly, the newest request wins, and a bad edit leaves the last good
// simulator. Run under ThreadSanitizer too (scripts/sanitize.sh tsan).
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <chrono>
#include <thread>

#include "test_util.h"
#include "tof/viewer/simulation_worker.h"

namespace tof {
namespace {

// The shared moving ball (tests/scenes/moving_ball.toml): six frames, the ball in different places.
const std::string kScene = std::string(TOF_SOURCE_DIR) + "/tests/scenes/moving_ball.toml";

SimulationResult wait_for(SimulationWorker& worker, uint64_t id) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (std::chrono::steady_clock::now() < deadline) {
    if (auto r = worker.poll(); r && r->request_id == id) return *r;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  ADD_FAILURE() << "no result for request " << id;
  return {};
}

TEST(SimulationWorker, RendersWhatTheSimulatorRendersAndTheNewestRequestWins) {
  // One TBB thread: ThreadSanitizer cannot see TBB's own synchronisation, and this test is
  // about the worker's.
  tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
  const std::string& scene = kScene;
  const Simulator direct(parse_scene_file(scene), 5);
  SimulationWorker worker;
  uint64_t last = 0;
  for (int frame = 0; frame < 6; ++frame) last = worker.request({scene, {}, 5, frame});
  const SimulationResult result = wait_for(worker, last);
  ASSERT_TRUE(result.image) << result.error;
  EXPECT_EQ(result.frame, 5);
  const Frame expected = direct.render(5);
  for (const auto& [name, channel] : expected.channels)
    EXPECT_EQ(result.image->channels.at(name).bytes, channel.bytes) << name;
  EXPECT_FALSE(worker.poll());  // older requests were dropped, not delivered late

  // A bad edit: an error, and the last good simulator stays.
  const uint64_t bad = worker.request({scene, {{"sensor.phases", "2"}}, 5, 1});
  const SimulationResult refused = wait_for(worker, bad);
  EXPECT_FALSE(refused.image);
  EXPECT_NE(refused.error.find("--set sensor.phases=2: error"), std::string::npos) << refused.error;
  EXPECT_EQ(refused.simulator, result.simulator);
  const uint64_t good = worker.request({scene, {{"object.wall.nir_reflectivity", "0.3"}}, 5, 2});
  const SimulationResult edited = wait_for(worker, good);
  ASSERT_TRUE(edited.image) << edited.error;
  EXPECT_NE(edited.simulator, result.simulator);
  while (worker.busy()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
}

}  // namespace
}  // namespace tof

namespace tof {
namespace {

// What a refined multipath frame must be, built here from the simulator's own halves: the
// taps (the exact light, and the sampled light kept apart for the indirect filter) of passes
// 0 .. passes-1 averaged, then the pixel stages, told how many passes' paths they see.
Frame refined(const Simulator& sim, int passes) {
  auto averaged = [](const std::string& name) { return name.rfind("tap_", 0) == 0 || name.rfind("sampled_", 0) == 0; };
  Frame out = sim.gather_taps(0, 0);
  for (int pass = 1; pass < passes; ++pass) {
    const Frame more = sim.gather_taps(0, pass);
    for (auto& [name, channel] : out.channels)
      if (averaged(name))
        for (size_t i = 0; i < channel.element_count(); ++i)
          channel.data<float>()[i] += more.channels.at(name).data<float>()[i];
  }
  for (auto& [name, channel] : out.channels)
    if (averaged(name))
      for (size_t i = 0; i < channel.element_count(); ++i) channel.data<float>()[i] *= 1.0f / float(passes);
  sim.run_pixel_stages(out, {}, passes);
  return out;
}

void expect_refined(const SimulationResult& r, const Simulator& sim) {
  ASSERT_TRUE(r.image) << r.error;
  EXPECT_EQ(r.paths_per_sample, 4 * r.passes);
  const Frame expected = refined(sim, r.passes);
  for (const char* name : {"tap_a_0", "intensity", "distance"}) {
    const float* got = r.image->channels.at(name).data<float>();
    const float* want = expected.channels.at(name).data<float>();
    for (int i = 0; i < 12 * 9; ++i)
      EXPECT_NEAR(got[i], want[i], 1e-5f * std::abs(want[i]) + 1e-6f)
          << name << " " << i << ", " << r.passes << " passes";
  }
}

// A multipath frame refines while nothing newer is asked for: each delivery averages the
// taps of one more independent set of light paths (Simulator::gather_taps with its pass
// index), then runs the pixel stages; a new request restarts from the first pass.
TEST(SimulationWorker, MultipathFramesRefineProgressivelyAndAnEditRestarts) {
  tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
  test::TempDir dir;
  const std::string scene = dir.write("corner.toml", R"(format = 1
[sensor]
resolution = [12, 9]
noise = false
[sampling]
bounces = 2
indirect_samples = 4
[[object]]
name = "back"
shape = "plane"
position = [0.0, 0.0, -2.0]
[[object]]
name = "side"
shape = "plane"
position = [1.0, 0.0, -1.0]
orientation = { axis = [0.0, 1.0, 0.0], angle_deg = -90.0 }
)");
  const Simulator direct(parse_scene_file(scene), 3);
  SimulationWorker worker;
  worker.set_max_passes(3);
  const uint64_t id = worker.request({scene, {}, 3, 0});
  SimulationResult last = wait_for(worker, id);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (last.passes < 3 && std::chrono::steady_clock::now() < deadline) {
    if (auto r = worker.poll()) last = *r;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  ASSERT_EQ(last.passes, 3);
  EXPECT_EQ(last.request_id, id);
  expect_refined(last, direct);
  EXPECT_NE(last.image->channels.at("tap_a_0").bytes, direct.render(0).channels.at("tap_a_0").bytes)
      << "further sets of paths change the estimate";
  while (worker.refining()) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  EXPECT_FALSE(worker.poll()) << "no more than max_passes";
  // An edit starts over: whatever pass it has reached, it averages the edited scene's passes
  // from the first one.
  const std::vector<Override> edit = {{"object.back.nir_reflectivity", "0.5"}};
  const uint64_t edited = worker.request({scene, edit, 3, 0});
  const SimulationResult restart = wait_for(worker, edited);
  expect_refined(restart, Simulator(parse_scene_file(scene, edit), 3));
}

}  // namespace
}  // namespace tof

#include "../src/render/mesh_bvh.h"  // its build counter

namespace tof {
namespace {

// An edit re-simulates without loading a model file again or building its BVH: the edited
// scene's Simulator shares the loaded model and its BVH with the one the viewer holds. Its
// frames are those of a Simulator built from nothing with the same edits.
TEST(SimulationWorker, EditsLoadNoModelAndBuildNoBvh) {
  tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
  test::TempDir dir;
  dir.write("quad.obj", "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nf 1 2 3\nf 1 3 4\n");
  const std::string scene = dir.write("scene.toml", R"(format = 1
[sensor]
resolution = [16, 12]
[[object]]
name = "quad"
file = "quad.obj"
position = [0.0, 0.0, -2.0]
)");
  std::optional<SimulationWorker> worker(std::in_place);
  std::optional<SimulationResult> first = wait_for(*worker, worker->request({scene, {}, 1, 0}));
  ASSERT_TRUE(first->image) << first->error;
  const size_t builds = mesh_bvh_builds();
  const Model* model = first->simulator->scene().objects[0].model.get();
  const std::vector<std::vector<Override>> edits = {
      {{"object.quad.position", "[0.1, 0.0, -2.0]"}},
      {{"object.quad.nir_reflectivity", "0.3"}},
      {{"sensor.exposure_time_s", "2e-3"}},
      {{"camera.position", "[0.0, 0.2, 0.0]"}},
  };
  for (const auto& edit : edits) {
    const SimulationResult r = wait_for(*worker, worker->request({scene, edit, 1, 0}));
    ASSERT_TRUE(r.image) << r.error;
    EXPECT_NE(r.simulator, first->simulator) << edit[0].key;
    EXPECT_EQ(r.simulator->scene().objects[0].model.get(), model) << edit[0].key << ": the model was loaded again";
    EXPECT_EQ(mesh_bvh_builds(), builds) << edit[0].key << ": a BVH was built again";
    const Frame expected = Simulator(parse_scene_file(scene, edit), 1).render(0);
    for (const auto& [name, channel] : expected.channels)
      EXPECT_EQ(r.image->channels.at(name).bytes, channel.bytes) << edit[0].key << ": " << name;
  }
  // Nothing is kept once nothing holds the scene: the next Simulator loads and builds anew.
  first.reset();
  worker.reset();
  const Simulator fresh(parse_scene_file(scene), 1);
  EXPECT_EQ(mesh_bvh_builds(), builds + 1);
}

}  // namespace
}  // namespace tof
