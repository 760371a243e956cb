#pragma once
// Simulates frames off the UI thread: the UI asks for (scene edits, frame) and polls for the
// result, so that the window stays responsive. Only the newest request matters: older ones
// still waiting are dropped. A scene the edits break comes back as an error and the last
// good simulator is kept.
//
// Multipath frames (sampling.bounces > 0) refine progressively: once a request's frame is
// delivered and nothing newer waits, the worker traces further independent sets of light
// paths for the same frame and delivers, after each, the frame whose taps are the mean of all
// passes so far (then the pixel stages), until `max_passes`. A new request stops it at once.
#include <condition_variable>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "tof/core/frame.h"
#include "tof/scene/scene_desc.h"
#include "tof/simulator.h"

namespace tof {

struct SimulationRequest {
  std::string scene_path;
  std::vector<Override> overrides;
  uint64_t seed = 0;
  int frame = 0;
  uint64_t id = 0;  // set by request()
};

struct SimulationResult {
  uint64_t request_id = 0;
  int frame = 0;
  std::shared_ptr<const Frame> image;          // null when the request failed
  std::shared_ptr<const Simulator> simulator;  // the one that rendered it (or the last good one)
  std::vector<Override> overrides;             // the edits it was made with
  std::string error;                           // empty on success; FILE:LINE:COL: error: ... for a bad edit
  int passes = 1;                              // sets of light paths averaged into `image`
  int paths_per_sample = 0;                    // passes x sampling.indirect_samples; 0 without multipath
};

class SimulationWorker {
 public:
  SimulationWorker();
  ~SimulationWorker();
  // Starts from a simulator already built for `as` (so its scene is not loaded twice); call
  // before the first request.
  void adopt(std::shared_ptr<const Simulator> simulator, const SimulationRequest& as);
  // Returns the request's id.
  uint64_t request(SimulationRequest r);
  // The newest finished result not yet taken, if any.
  std::optional<SimulationResult> poll();
  // True while a request waits or runs (not while a delivered frame refines).
  bool busy() const;
  // True while a multipath frame refines.
  bool refining() const;
  // Passes a multipath frame refines to (1: no refinement); call before the first request.
  void set_max_passes(int passes) { max_passes_ = passes; }

 private:
  void work();
  // Further passes of the delivered multipath frame `base` (pass 0) until a request arrives.
  void refine(SimulationResult result, Frame base);
  static std::string key_of(const SimulationRequest& r);

  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::optional<SimulationRequest> pending_;
  std::optional<SimulationResult> done_;
  bool running_ = false, refining_ = false, stop_ = false;
  int max_passes_ = 64;
  uint64_t next_id_ = 1;
  // Worker thread only: the simulator of the current scene edits.
  std::shared_ptr<const Simulator> simulator_;
  std::string simulator_key_;
  std::thread thread_;
};

}  // namespace tof
