#pragma once
// What the viewer's images show, as numbers: a channel of a frame, or its error against the
// ground truth, as floats (NaN where there is nothing to show), with its unit. Kept apart
// from the drawing so that tests can check them without a window.
#include <string>
#include <vector>

#include "tof/core/frame.h"

namespace tof {

struct ImageValues {
  int width = 0, height = 0, components = 1;
  std::vector<float> values;
  std::string unit;
};

// Names an image panel offers for a frame: its channels, then distance_error and depth_error
// when the frame has what they need.
std::vector<std::string> viewable_images(const Frame& frame);
// A channel's values; "distance_error" = distance - gt_distance, likewise depth, NaN where the
// measurement is not valid or the pixel-centre ray hits nothing (gt 0): only pixels that
// measure something seen have an error.
ImageValues image_values(const Frame& frame, const std::string& name);
// The frame channel an image is made from: "distance" for "distance_error".
std::string source_channel(const std::string& image);

}  // namespace tof
