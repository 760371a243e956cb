#include "tof/viewer/simulation_worker.h"

#include "tof/core/error.h"

namespace tof {

SimulationWorker::SimulationWorker() : thread_([this] { work(); }) {}

SimulationWorker::~SimulationWorker() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  thread_.join();
}

std::string SimulationWorker::key_of(const SimulationRequest& r) {
  std::string key = r.scene_path + '\n' + std::to_string(r.seed);
  for (const auto& o : r.overrides) key += '\n' + o.key + '=' + o.value;
  return key;
}

void SimulationWorker::adopt(std::shared_ptr<const Simulator> simulator, const SimulationRequest& as) {
  std::lock_guard lock(mutex_);  // the worker reads these only after taking a request
  simulator_ = std::move(simulator);
  simulator_key_ = key_of(as);
}

uint64_t SimulationWorker::request(SimulationRequest r) {
  std::lock_guard lock(mutex_);
  r.id = next_id_++;
  const uint64_t id = r.id;
  pending_ = std::move(r);
  wake_.notify_all();
  return id;
}

std::optional<SimulationResult> SimulationWorker::poll() {
  std::lock_guard lock(mutex_);
  std::optional<SimulationResult> out = std::move(done_);
  done_.reset();
  return out;
}

bool SimulationWorker::busy() const {
  std::lock_guard lock(mutex_);
  return pending_.has_value() || running_;
}

void SimulationWorker::work() {
  for (;;) {
    SimulationRequest r;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return stop_ || pending_; });
      if (stop_) return;
      r = std::move(*pending_);
      pending_.reset();
      running_ = true;
    }
    SimulationResult result;
    result.request_id = r.id;
    result.frame = r.frame;
    result.overrides = r.overrides;
    // The simulator is rebuilt only when the scene or its edits changed.
    const std::string key = key_of(r);
    try {
      if (!simulator_ || key != simulator_key_) {
        simulator_ = std::make_shared<const Simulator>(parse_scene_file(r.scene_path, r.overrides), r.seed);
        simulator_key_ = key;
      }
      const int frame = std::clamp(r.frame, 0, simulator_->frame_count() - 1);
      result.frame = frame;
      result.image = std::make_shared<const Frame>(simulator_->render(frame));
    } catch (const std::exception& e) {
      result.error = e.what();
    }
    result.simulator = simulator_;
    {
      std::lock_guard lock(mutex_);
      done_ = std::move(result);
      running_ = false;
    }
  }
}

}  // namespace tof
