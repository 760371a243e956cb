#pragma once
// The viewer's editing column: every sensor and sampling key, the pipeline stages'
// parameters, object reflectivity and poses, the camera pose, keyframes at the current
// time, and saving the edited scene. Every change becomes an override in SceneEdits.
#include <map>
#include <string>

#include "tof/simulator.h"
#include "tof/viewer/scene_edits.h"

namespace tof {

class EditorPanel {
 public:
  // Draws the widgets for the scene `sim` simulates (the last good state) at `time_s`;
  // returns true when an edit was made. `state_version` changes with every new good state.
  bool draw(const Simulator& sim, uint64_t state_version, double time_s, SceneEdits& edits);

 private:
  bool text_field(const std::string& label, const std::string& key, const std::string& current, SceneEdits& edits);
  bool sensor_and_sampling(const Simulator& sim, SceneEdits& edits);
  bool stages(const Simulator& sim, SceneEdits& edits);
  bool objects(const Simulator& sim, double time_s, SceneEdits& edits);
  bool camera(const Simulator& sim, double time_s, SceneEdits& edits);
  void save(SceneEdits& edits);

  uint64_t version_ = ~uint64_t(0);
  std::map<std::string, std::string> text_;  // what the text fields show, by key
  int selected_object_ = 0;
  std::string save_path_, save_status_;
};

}  // namespace tof
