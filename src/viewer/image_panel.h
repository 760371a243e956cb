#pragma once
// One image of the viewer: a channel of the current frame (or its error against the ground
// truth) through a colour map over a range (percentiles of the image, dragged, or shared with
// the panes before it), with a colour bar, the value under the mouse, and the statistics and
// histogram of a dragged region.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "image_stats.h"
#include "image_values.h"
#include "tof/core/frame.h"

namespace tof {

// The range panes share in one UI frame: the first pane that shares sets it, the others show it.
struct SharedRange {
  std::optional<ValueRange> range;
  int leader = -1;  // that pane's index
};

class ImagePanel {
 public:
  // Signed images (errors, phase images) start with the diverging map.
  explicit ImagePanel(std::string image) { show(std::move(image)); }
  ~ImagePanel();
  ImagePanel(const ImagePanel&) = delete;
  ImagePanel& operator=(const ImagePanel&) = delete;
  // The image shown (a channel name, distance_error, depth_error), with its default map.
  void show(std::string image);
  // A fixed range instead of the automatic one.
  void set_range(ValueRange range);
  // Draws the panel in the current ImGui window, `size` pixels wide for the image.
  // `version` changes whenever `frame` is a different frame.
  void draw(const Frame* frame, uint64_t version, int id, float width_px, SharedRange& shared);

 private:
  void update_texture(const Frame& frame, uint64_t version, bool follows_shared);
  void region_and_histogram(const Frame& frame, float width_px);

  std::string image_;
  int colour_map_ = 0;  // 0 turbo, 1 grey, 2 diverging
  bool auto_range_ = true;
  float cut_pct_ = 1.0f;  // the automatic range: from this percentile to 100 minus it
  bool share_range_ = false;
  float low_ = 0, high_ = 1;
  unsigned texture_ = 0;
  uint64_t shown_ = 0;  // the frame version the texture holds (0: none)
  std::string shown_image_;
  int shown_map_ = -1;
  float shown_low_ = 0, shown_high_ = 0;
  ImageValues values_;
  // A dragged region (pixels) and what it holds, recomputed when the image or region changes.
  std::optional<PixelRect> region_;
  bool dragging_ = false;
  int drag_u_ = 0, drag_v_ = 0;
  RegionStats stats_;
  Histogram histogram_;
  std::string stats_key_;
};

}  // namespace tof
