#pragma once
// One image of the viewer: a channel of the current frame (or its error against the ground
// truth) through a colour map over an adjustable range, with a colour bar and the value under
// the mouse.
#include <cstdint>
#include <string>
#include <vector>

#include "tof/core/frame.h"

namespace tof {

// The values of a channel or derived image as floats (NaN where there is nothing), and its unit.
struct ImageValues {
  int width = 0, height = 0, components = 1;
  std::vector<float> values;
  std::string unit;
};

// Names the panel offers for a frame: its channels, then distance_error and depth_error when
// the frame has what they need.
std::vector<std::string> viewable_images(const Frame& frame);
// "distance_error" = distance - gt_distance where valid (NaN elsewhere); likewise depth.
ImageValues image_values(const Frame& frame, const std::string& name);

class ImagePanel {
 public:
  // Signed images (errors, phase images) start with the diverging map.
  explicit ImagePanel(std::string image)
      : image_(std::move(image)),
        colour_map_(image_.find("error") != std::string::npos || image_.rfind("phase_", 0) == 0 ? 2 : 0) {}
  ~ImagePanel();
  ImagePanel(const ImagePanel&) = delete;
  ImagePanel& operator=(const ImagePanel&) = delete;
  // Draws the panel in the current ImGui window, `size` pixels wide for the image.
  // `version` changes whenever `frame` is a different frame.
  void draw(const Frame* frame, uint64_t version, int id, float width_px);

 private:
  void update_texture(const Frame& frame, uint64_t version);
  void auto_range(const ImageValues& v);

  std::string image_;
  int colour_map_ = 0;  // 0 turbo, 1 grey, 2 diverging
  bool auto_range_ = true;
  float low_ = 0, high_ = 1;
  unsigned texture_ = 0;
  uint64_t shown_ = 0;  // the frame version the texture holds (0: none)
  std::string shown_image_;
  int shown_map_ = -1;
  float shown_low_ = 0, shown_high_ = 0;
  ImageValues values_;
};

}  // namespace tof
