#pragma once
// `tofsim view`: the interactive viewer (Dear ImGui on GLFW and OpenGL 3).
#include <cstdint>
#include <string>
#include <vector>

#include "tof/scene/scene_desc.h"

namespace tof {

struct ViewerOptions {
  std::string scene;
  std::vector<Override> overrides;  // --set
  uint64_t seed = 0;
  int frame = 0;                     // the frame shown first
  std::string screenshot;            // when set: draw the UI for `frame` once, save it as PNG, exit
  std::vector<Override> edits;       // applied as UI edits once the scene is shown (--edit)
  int width = 1600, height = 950;    // window size
};

// Returns the process exit status: 0, or 1 when no window can be opened or the screenshot
// cannot be written. The scene must already be known to parse (bad input is the caller's exit 2).
int run_viewer(const ViewerOptions& options);

}  // namespace tof
