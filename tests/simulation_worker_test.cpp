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

constexpr const char* kScene = R"(format = 1
[sensor]
resolution = [24, 18]
[sequence]
frames = 6
[[object]]
name = "wall"
shape = "plane"
size = [4.0, 4.0]
position = [0.0, 0.0, -2.0]
[[object]]
name = "ball"
shape = "sphere"
radius = 0.3
keys = [ { time_s = 0.0, position = [-0.5, 0.0, -1.5] }, { time_s = 0.2, position = [0.5, 0.0, -1.5] } ]
)";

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
  test::TempDir dir;
  const std::string scene = dir.write("scene.toml", kScene);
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
