#include "image_panel.h"

#include <GL/gl.h>
#include <imgui.h>

#include <algorithm>
#include <cfloat>
#include <cmath>

#include <fmt/format.h>

#include "tof/io/colour_map.h"
#include "tof/core/channel_id.h"

namespace tof {

namespace {

bool is_signed_image(const std::string& image) {
  return image.find("error") != std::string::npos || image.rfind("phase_", 0) == 0;
}

std::array<float, 3> colour_of(int map, float x) { return map == 0 ? turbo(x) : map == 1 ? grey(x) : diverging(x); }

constexpr int kHistogramBins = 64;

}  // namespace

void ImagePanel::show(std::string image) {
  image_ = std::move(image);
  colour_map_ = is_signed_image(image_) ? 2 : 0;
  region_.reset();
  shown_ = 0;
}

void ImagePanel::set_range(ValueRange range) {
  auto_range_ = false;
  low_ = range.low, high_ = range.high;
}

ImagePanel::~ImagePanel() {
  if (texture_) glDeleteTextures(1, &texture_);
}

void ImagePanel::update_texture(const Frame& frame, uint64_t version, bool follows_shared) {
  if (shown_ != version || shown_image_ != image_) {
    values_ = image_values(frame, image_);
    if (values_.components == 1 && region_)  // a region outside a resized image is dropped
      if (region_->x1 > values_.width || region_->y1 > values_.height) region_.reset();
  }
  if (auto_range_ && !follows_shared && (shown_ != version || shown_image_ != image_ || shown_map_ != colour_map_)) {
    const ValueRange r = percentile_range(values_, cut_pct_, 100.0 - cut_pct_, colour_map_ == 2);
    low_ = r.low, high_ = r.high;
  }
  if (shown_ == version && shown_image_ == image_ && shown_map_ == colour_map_ && shown_low_ == low_ &&
      shown_high_ == high_)
    return;
  shown_ = version, shown_image_ = image_, shown_map_ = colour_map_, shown_low_ = low_, shown_high_ = high_;
  const size_t pixels = size_t(values_.width) * values_.height;
  std::vector<uint8_t> rgba(pixels * 4, 255);
  const float scale = high_ > low_ ? 1.0f / (high_ - low_) : 0.0f;
  for (size_t p = 0; p < pixels; ++p) {
    std::array<float, 3> c = {0, 0, 0};
    if (values_.components == 3) {  // normals: (n + 1) / 2
      for (int k = 0; k < 3; ++k) c[size_t(k)] = (values_.values[3 * p + size_t(k)] + 1) / 2;
    } else if (std::isfinite(values_.values[p])) {
      c = colour_of(colour_map_, (values_.values[p] - low_) * scale);
    }
    for (int k = 0; k < 3; ++k)
      rgba[4 * p + size_t(k)] = uint8_t(std::lround(std::clamp(c[size_t(k)], 0.0f, 1.0f) * 255));
  }
  if (!texture_) glGenTextures(1, &texture_);
  glBindTexture(GL_TEXTURE_2D, texture_);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA, values_.width, values_.height, 0, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
}

void ImagePanel::draw(const Frame* frame, uint64_t version, int id, float width_px, SharedRange& shared) {
  ImGui::PushID(id);
  const bool follows = share_range_ && shared.range && shared.leader != id;
  if (frame) {
    const std::vector<std::string> names = viewable_images(*frame);
    ImGui::SetNextItemWidth(std::min(200.0f, width_px * 0.45f));
    if (ImGui::BeginCombo("##image", image_.c_str())) {
      for (const auto& n : names)
        if (ImGui::Selectable(n.c_str(), n == image_)) show(n);
      ImGui::EndCombo();
    }
    ImGui::SameLine();
    ImGui::SetNextItemWidth(std::min(110.0f, width_px * 0.25f));
    ImGui::Combo("##map", &colour_map_, "turbo\0grey\0diverging\0");
    ImGui::SameLine();
    ImGui::Checkbox("share range", &share_range_);
    if (ImGui::IsItemHovered())
      ImGui::SetTooltip("the first pane that shares its range sets it for every other pane that shares");
    if (follows) {
      ImGui::TextDisabled("range of pane %d", shared.leader + 1);
    } else {
      const bool was_auto = auto_range_;
      ImGui::Checkbox("auto range", &auto_range_);
      if (auto_range_) {
        ImGui::SameLine();
        ImGui::SetNextItemWidth(std::min(150.0f, width_px * 0.35f));
        if (ImGui::SliderFloat("##cut", &cut_pct_, 0.0f, 10.0f, "cut %.1f%% each end")) shown_ = 0;
        if (ImGui::IsItemHovered())
          ImGui::SetTooltip(
              "the range runs from this percentile of the image's values to 100 minus it (0: min to max)");
        if (!was_auto) shown_ = 0;  // recompute
      } else {
        ImGui::SetNextItemWidth(width_px * 0.7f);
        ImGui::DragFloatRange2("range", &low_, &high_, std::max(1e-4f, (high_ - low_) * 0.005f), 0, 0, "%.4g", "%.4g");
      }
    }
  }
  if (!frame || !frame->channels.count(source_channel(image_))) {
    ImGui::TextDisabled("%s: not in this frame", image_.c_str());
    ImGui::PopID();
    return;
  }
  if (follows) low_ = shared.range->low, high_ = shared.range->high;
  update_texture(*frame, version, follows);
  if (share_range_ && !shared.range) shared = {ValueRange{low_, high_}, id};
  const float height_px = width_px * float(values_.height) / float(std::max(1, values_.width));
  const ImVec2 origin = ImGui::GetCursorScreenPos();
  ImGui::Image(reinterpret_cast<ImTextureID>(static_cast<intptr_t>(texture_)), ImVec2(width_px, height_px));
  // The pixel under the mouse, its value, and a region dragged with the left button (a click
  // or the right button clears it).
  const ImVec2 m = ImGui::GetMousePos();
  const int u = std::clamp(int((m.x - origin.x) / width_px * float(values_.width)), 0, values_.width - 1);
  const int v = std::clamp(int((m.y - origin.y) / height_px * float(values_.height)), 0, values_.height - 1);
  std::string readout = " ";
  if (ImGui::IsItemHovered()) {
    const size_t p = size_t(v) * values_.width + size_t(u);
    if (values_.components == 3)
      readout = fmt::format("({}, {}): ({:.3f}, {:.3f}, {:.3f})", u, v, values_.values[3 * p],
                            values_.values[3 * p + 1], values_.values[3 * p + 2]);
    else
      readout = fmt::format("({}, {}): {:.6g} {}", u, v, values_.values[p], values_.unit);
    if (ImGui::IsMouseClicked(ImGuiMouseButton_Left)) dragging_ = true, drag_u_ = u, drag_v_ = v;
    if (ImGui::IsMouseClicked(ImGuiMouseButton_Right)) region_.reset();
  }
  if (dragging_) {
    const PixelRect r = PixelRect::spanning(drag_u_, drag_v_, u, v, values_.width, values_.height);
    region_ = r.pixel_count() > 1 ? std::optional<PixelRect>(r) : std::nullopt;
    if (!ImGui::IsMouseDown(ImGuiMouseButton_Left)) dragging_ = false;
  }
  ImDrawList* draw = ImGui::GetWindowDrawList();
  if (region_) {
    const float sx = width_px / float(values_.width), sy = height_px / float(values_.height);
    draw->AddRect(ImVec2(origin.x + region_->x0 * sx, origin.y + region_->y0 * sy),
                  ImVec2(origin.x + region_->x1 * sx, origin.y + region_->y1 * sy), IM_COL32(255, 255, 255, 230), 0, 0,
                  1.5f);
  }
  // Colour bar with its range.
  if (values_.components == 1) {
    const ImVec2 bar = ImGui::GetCursorScreenPos();
    const float bar_h = 10;
    for (int i = 0; i < 64; ++i) {
      const auto c = colour_of(colour_map_, (i + 0.5f) / 64);
      draw->AddRectFilled(ImVec2(bar.x + width_px * i / 64, bar.y),
                          ImVec2(bar.x + width_px * (i + 1) / 64, bar.y + bar_h),
                          ImGui::ColorConvertFloat4ToU32(ImVec4(c[0], c[1], c[2], 1)));
    }
    ImGui::Dummy(ImVec2(width_px, bar_h));
    ImGui::Text("%.4g", low_);
    const std::string hi = fmt::format("{:.4g} {}", high_, values_.unit);
    ImGui::SameLine(std::max(0.0f, width_px - ImGui::CalcTextSize(hi.c_str()).x));
    ImGui::TextUnformatted(hi.c_str());
  }
  ImGui::TextUnformatted(readout.c_str());
  if (values_.components == 1) region_and_histogram(*frame, width_px);
  ImGui::PopID();
}

void ImagePanel::region_and_histogram(const Frame& frame, float width_px) {
  const PixelRect whole{0, 0, values_.width, values_.height};
  const PixelRect& r = region_ ? *region_ : whole;
  const std::string key = fmt::format("{} {} {} {} {} {} {} {}", shown_, image_, r.x0, r.y0, r.x1, r.y1, low_, high_);
  if (key != stats_key_) {
    stats_key_ = key;
    auto valid = frame.channels.find(channel::valid.name);
    const bool same_size =
        valid != frame.channels.end() && valid->second.width == values_.width && valid->second.height == values_.height;
    stats_ = region_stats(values_, same_size ? valid->second.data<uint8_t>() : nullptr, r);
    histogram_ = region_histogram(values_, r, {low_, high_}, kHistogramBins);
  }
  const std::string what = region_ ? fmt::format("region {} x {} px", r.x1 - r.x0, r.y1 - r.y0) : "image";
  ImGui::Text("%s: mean %.5g, sd %.4g %s, valid %.1f%%", what.c_str(), stats_.mean, stats_.sigma, values_.unit.c_str(),
              100.0 * stats_.valid_share);
  ImGui::PlotHistogram("##histogram", histogram_.counts.data(), int(histogram_.counts.size()), 0, nullptr, 0.0f,
                       FLT_MAX, ImVec2(width_px, 24));
  if (ImGui::IsItemHovered())
    ImGui::SetTooltip("%s over the colour range in %d bins; %zu values below it, %zu above", what.c_str(),
                      kHistogramBins, histogram_.below, histogram_.above);
}

}  // namespace tof
