#include "image_panel.h"

#include <GL/gl.h>
#include <imgui.h>

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "tof/io/channels.h"
#include "tof/io/colour_map.h"

namespace tof {

std::vector<std::string> viewable_images(const Frame& frame) {
  std::vector<std::string> out;
  for (const auto& [name, channel] : frame.channels) out.push_back(name);
  auto has = [&](const char* n) { return frame.channels.count(n) > 0; };
  if (has("distance") && has("gt_distance") && has("valid")) out.push_back("distance_error");
  if (has("depth") && has("gt_depth") && has("valid")) out.push_back("depth_error");
  return out;
}

namespace {

bool is_error_image(const std::string& name) { return name == "distance_error" || name == "depth_error"; }

// The frame channel an image is made from: "distance" for "distance_error".
std::string source_channel(const std::string& name) {
  return is_error_image(name) ? name.substr(0, name.find('_')) : name;
}

}  // namespace

ImageValues image_values(const Frame& frame, const std::string& name) {
  ImageValues v;
  const bool error = is_error_image(name);
  const std::string base = source_channel(name);
  auto it = frame.channels.find(base);
  if (it == frame.channels.end()) return v;
  const Channel& c = it->second;
  v.width = c.width, v.height = c.height, v.components = c.components;
  v.values.resize(c.element_count());
  for (size_t i = 0; i < v.values.size(); ++i)
    v.values[i] = c.dtype == DType::f32   ? c.data<float>()[i]
                  : c.dtype == DType::i32 ? float(c.data<int32_t>()[i])
                                          : float(c.data<uint8_t>()[i]);
  if (auto info = describe_channel(base)) v.unit = info->unit;
  if (error) {
    const float* truth = frame.channels.at("gt_" + base).data<float>();
    const uint8_t* valid = frame.channels.at("valid").data<uint8_t>();
    for (size_t i = 0; i < v.values.size(); ++i) v.values[i] = valid[i] ? v.values[i] - truth[i] : NAN;
  }
  return v;
}

ImagePanel::~ImagePanel() {
  if (texture_) glDeleteTextures(1, &texture_);
}

void ImagePanel::auto_range(const ImageValues& v) {
  float lo = INFINITY, hi = -INFINITY;
  for (float x : v.values)
    if (std::isfinite(x)) lo = std::min(lo, x), hi = std::max(hi, x);
  if (!(lo <= hi)) lo = 0, hi = 1;
  if (colour_map_ == 2) {  // diverging: symmetric about 0
    const float m = std::max(std::fabs(lo), std::fabs(hi));
    lo = -m, hi = m;
  }
  if (hi <= lo) hi = lo + 1;
  low_ = lo, high_ = hi;
}

void ImagePanel::update_texture(const Frame& frame, uint64_t version) {
  if (shown_ == version && shown_image_ == image_ && shown_map_ == colour_map_ && shown_low_ == low_ &&
      shown_high_ == high_)
    return;
  if (shown_ != version || shown_image_ != image_) {
    values_ = image_values(frame, image_);
    if (auto_range_) auto_range(values_);
  }
  shown_ = version, shown_image_ = image_, shown_map_ = colour_map_, shown_low_ = low_, shown_high_ = high_;
  const size_t pixels = size_t(values_.width) * values_.height;
  std::vector<uint8_t> rgba(pixels * 4, 255);
  const float scale = high_ > low_ ? 1.0f / (high_ - low_) : 0.0f;
  for (size_t p = 0; p < pixels; ++p) {
    std::array<float, 3> c = {0, 0, 0};
    if (values_.components == 3) {  // normals: (n + 1) / 2
      for (int k = 0; k < 3; ++k) c[size_t(k)] = (values_.values[3 * p + size_t(k)] + 1) / 2;
    } else if (std::isfinite(values_.values[p])) {
      const float x = (values_.values[p] - low_) * scale;
      c = colour_map_ == 0 ? turbo(x) : colour_map_ == 1 ? grey(x) : diverging(x);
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

void ImagePanel::draw(const Frame* frame, uint64_t version, int id, float width_px) {
  ImGui::PushID(id);
  if (frame) {
    const std::vector<std::string> names = viewable_images(*frame);
    ImGui::SetNextItemWidth(std::min(200.0f, width_px * 0.45f));
    if (ImGui::BeginCombo("##image", image_.c_str())) {
      for (const auto& n : names)
        if (ImGui::Selectable(n.c_str(), n == image_)) image_ = n;
      ImGui::EndCombo();
    }
    ImGui::SameLine();
    ImGui::SetNextItemWidth(std::min(110.0f, width_px * 0.25f));
    const int before = colour_map_;
    ImGui::Combo("##map", &colour_map_, "turbo\0grey\0diverging\0");
    ImGui::SameLine();
    const bool was_auto = auto_range_;
    ImGui::Checkbox("auto range", &auto_range_);
    if ((auto_range_ && !was_auto) || (auto_range_ && before != colour_map_)) shown_ = 0;  // recompute
    if (!auto_range_) {
      ImGui::SetNextItemWidth(width_px * 0.7f);
      ImGui::DragFloatRange2("range", &low_, &high_, std::max(1e-4f, (high_ - low_) * 0.005f), 0, 0, "%.4g", "%.4g");
    }
  }
  if (!frame || !frame->channels.count(source_channel(image_))) {
    ImGui::TextDisabled("%s: not in this frame", image_.c_str());
    ImGui::PopID();
    return;
  }
  update_texture(*frame, version);
  const float height_px = width_px * float(values_.height) / float(std::max(1, values_.width));
  const ImVec2 origin = ImGui::GetCursorScreenPos();
  ImGui::Image(reinterpret_cast<ImTextureID>(static_cast<intptr_t>(texture_)), ImVec2(width_px, height_px));
  // The value under the mouse.
  std::string readout = " ";
  if (ImGui::IsItemHovered()) {
    const ImVec2 m = ImGui::GetMousePos();
    const int u = int((m.x - origin.x) / width_px * float(values_.width));
    const int v = int((m.y - origin.y) / height_px * float(values_.height));
    if (u >= 0 && v >= 0 && u < values_.width && v < values_.height) {
      const size_t p = size_t(v) * values_.width + size_t(u);
      if (values_.components == 3)
        readout = fmt::format("({}, {}): ({:.3f}, {:.3f}, {:.3f})", u, v, values_.values[3 * p],
                              values_.values[3 * p + 1], values_.values[3 * p + 2]);
      else
        readout = fmt::format("({}, {}): {:.6g} {}", u, v, values_.values[p], values_.unit);
    }
  }
  // Colour bar with its range.
  if (values_.components == 1) {
    ImDrawList* draw = ImGui::GetWindowDrawList();
    const ImVec2 bar = ImGui::GetCursorScreenPos();
    const float bar_h = 10;
    for (int i = 0; i < 64; ++i) {
      const float x = (i + 0.5f) / 64;
      const auto c = colour_map_ == 0 ? turbo(x) : colour_map_ == 1 ? grey(x) : diverging(x);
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
  ImGui::PopID();
}

}  // namespace tof
