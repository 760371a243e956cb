#include "tof/viewer/simulation_worker.h"

#include "tof/core/error.h"
#include "tof/core/channel_id.h"
#include "tof/scene/scene_keys.h"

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

bool SimulationWorker::refining() const {
  std::lock_guard lock(mutex_);
  return refining_;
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
    Frame base;  // a multipath frame's taps, the first pass of its refinement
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
      Frame taps = simulator_->gather_taps(frame);
      Frame shown = taps;
      simulator_->run_pixel_stages(shown);
      result.image = std::make_shared<const Frame>(std::move(shown));
      const SamplingDesc& sampling = simulator_->desc().sampling;
      if (sampling.bounces > 0) {
        result.paths_per_sample = indirect_samples_used(sampling);
        base = std::move(taps);
      }
    } catch (const std::exception& e) {
      result.error = e.what();
    }
    result.simulator = simulator_;
    const bool refines = result.error.empty() && result.paths_per_sample > 0 && max_passes_ > 1;
    {
      std::lock_guard lock(mutex_);
      done_ = result;
      running_ = false;
      refining_ = refines && !pending_ && !stop_;
    }
    if (refines) refine(std::move(result), std::move(base));
  }
}

void SimulationWorker::refine(SimulationResult result, Frame base) {
  // The sums of the tap (and transient) channels over the passes so far.
  std::vector<std::string> averaged;
  for (const auto& [name, channel] : base.channels)
    if (channel::tap_a.names(name) || channel::tap_b.names(name) || name == channel::transient.name ||
        channel::sampled_tap_a.names(name) || channel::sampled_tap_b.names(name) ||
        name == channel::sampled_transient.name)
      averaged.push_back(name);
  auto stop_asked = [&] {
    std::lock_guard lock(mutex_);
    return stop_ || pending_.has_value();
  };
  const int per_pass = result.paths_per_sample;
  try {
    for (int pass = 1; pass < max_passes_ && !stop_asked(); ++pass) {
      const Frame more = result.simulator->gather_taps(result.frame, pass, stop_asked);
      for (const std::string& name : averaged) {
        float* sum = base.channels.at(name).data<float>();
        const float* add = more.channels.at(name).data<float>();
        for (size_t i = 0, n = base.channels.at(name).element_count(); i < n; ++i) sum[i] += add[i];
      }
      Frame shown = base;
      const float mean = 1.0f / float(pass + 1);
      for (const std::string& name : averaged) {
        float* v = shown.channels.at(name).data<float>();
        for (size_t i = 0, n = shown.channels.at(name).element_count(); i < n; ++i) v[i] *= mean;
      }
      // The indirect filter narrows with the passes' paths.
      result.simulator->run_pixel_stages(shown, stop_asked, pass + 1);
      result.image = std::make_shared<const Frame>(std::move(shown));
      result.passes = pass + 1;
      result.paths_per_sample = per_pass * (pass + 1);
      std::lock_guard lock(mutex_);
      done_ = result;
    }
  } catch (const Cancelled&) {
    // a newer request: it restarts from pass 0
  } catch (const std::exception&) {
    // a refinement pass that fails changes nothing that was delivered
  }
  std::lock_guard lock(mutex_);
  refining_ = false;
}

}  // namespace tof
