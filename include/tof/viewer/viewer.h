#pragma once
// `tofsim view`: the interactive viewer (Dear ImGui on GLFW and OpenGL 3).
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "tof/scene/scene_desc.h"

namespace tof {

// A fixed value range for the panes that show `image` (--range IMAGE=LOW:HIGH).
struct PaneRange {
  std::string image;
  float low = 0, high = 1;
};

struct ViewerOptions {
  std::string scene;
  std::vector<Override> overrides;  // --set
  uint64_t seed = 0;
  int frame = 0;                // the frame shown first
  std::string screenshot;       // when set: draw the UI for `frame` once, save it as PNG, exit
  std::vector<Override> edits;  // applied as UI edits once the scene is shown (--edit)
  // The images of the panes, in order (--panes): 1, 2 or up to 4 names pick the layout; empty:
  // distance, amplitude, distance_error, gt_distance in four panes.
  std::vector<std::string> panes;
  std::vector<PaneRange> ranges;   // --range
  int width = 1600, height = 950;  // window size
  // The scene with `overrides`, already built (and so known to load); optional.
  std::shared_ptr<const class Simulator> simulator;
};

// Returns the process exit status: 0, or 1 when no window can be opened or the screenshot
// cannot be written. The scene should already be known to load (bad input is the caller's
// exit 2: pass the Simulator built to find out).
int run_viewer(const ViewerOptions& options);

// The panes' images when --panes does not choose: distance, amplitude, distance_error, gt_distance.
const std::vector<std::string>& default_panes();

// The images a pane can show for frames with these channels: the channels, then
// distance_error and depth_error when the frames have what they are made from.
std::vector<std::string> viewable_images(const std::vector<std::string>& channels);

// "IMAGE=LOW:HIGH" as a PaneRange. Throws InputError.
PaneRange parse_pane_range(const std::string& text);

}  // namespace tof
