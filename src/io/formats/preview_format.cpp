// preview: a colour-mapped 8-bit PNG of every selected channel for a quick look,
// OUTDIR/preview/<channel>/<frame>.png. Turbo over a fixed range where the unit gives one:
// distances and depths over [0, c / (2 f)), reflectivity over [0, 1]; phase images over
// [-m, m] with m their largest magnitude; other channels over their own [min, max]. Normals
// as RGB = (n + 1) / 2 (scene flow the same after scaling by its largest component), optical
// flow as a colour wheel, object ids as distinct colours, valid as white, black for nothing.
#include <algorithm>
#include <cmath>

#include "tof/io/atomic_file.h"
#include "tof/io/colour_map.h"
#include "tof/core/channels.h"
#include "tof/io/format.h"
#include "tof/io/png.h"
#include "tof/core/channel_id.h"

namespace tof {
namespace {

bool is_distance(const std::string& name) {
  return name == channel::distance.name || name == channel::depth.name || name == channel::gt_distance.name ||
         name == channel::gt_depth.name;
}

// A transient (H, W, bins) is no one picture: previews leave it out.
bool has_picture(const std::string& name) {
  const auto info = describe_channel(name);
  return !info || info->components != 0;
}

class Preview final : public OutputFormat {
 public:
  explicit Preview(ExportContext context) : c_(std::move(context)) {}
  std::vector<std::string> folders() const override {
    std::vector<std::string> out;
    for (const auto& name : c_.channels)
      if (has_picture(name)) out.push_back("preview/" + name);
    return out;
  }
  std::vector<std::string> files(int frame_index) const override {
    std::vector<std::string> out;
    for (const auto& name : c_.channels)
      if (has_picture(name)) out.push_back(frame_file("preview/" + name, frame_index, "png"));
    return out;
  }
  void write(const Frame& frame) const override {
    for (const auto& name : c_.channels) {
      if (!has_picture(name)) continue;
      const Channel& channel = frame.channels.at(name);
      write_file_atomically(c_.root + "/" + frame_file("preview/" + name, frame.index, "png"),
                            encode_png_rgb8(channel.width, channel.height, colours(name, channel)));
    }
  }

 private:
  std::vector<uint8_t> colours(const std::string& name, const Channel& channel) const {
    const size_t pixels = size_t(channel.width) * channel.height;
    std::vector<uint8_t> rgb(pixels * 3, 0);
    auto put = [&](size_t i, const std::array<float, 3>& c) {
      for (int k = 0; k < 3; ++k) rgb[3 * i + size_t(k)] = uint8_t(std::lround(c[size_t(k)] * 255.0f));
    };
    if (channel.components == 2 || channel.components == 3) {
      // Vectors: a unit normal as (n + 1) / 2; another vector (scene flow) scaled by its
      // largest component first; optical flow as a colour wheel (hue: direction, brightness:
      // length over the longest). Black where there is none (zero or NaN).
      const float* n = channel.data<float>();
      const size_t k = size_t(channel.components);
      auto finite_at = [&](size_t i) {
        for (size_t c = 0; c < k; ++c)
          if (!std::isfinite(n[k * i + c])) return false;
        return true;
      };
      float largest = 0;
      for (size_t i = 0; i < pixels; ++i)
        if (finite_at(i))
          for (size_t c = 0; c < k; ++c)
            largest = std::max(largest, k == 2 ? std::hypot(n[2 * i], n[2 * i + 1]) : std::fabs(n[k * i + c]));
      const float scale = name == channel::gt_normal.name ? 1.0f : largest > 0 ? 1.0f / largest : 0.0f;
      for (size_t i = 0; i < pixels; ++i) {
        if (!finite_at(i)) continue;
        if (k == 2) {
          const float length = std::hypot(n[2 * i], n[2 * i + 1]) * scale;
          const float hue = (std::atan2(n[2 * i + 1], n[2 * i]) / float(M_PI) + 1.0f) * 3.0f;  // [0, 6]
          std::array<float, 3> c;
          for (int j = 0; j < 3; ++j) {  // hue -> a fully saturated colour
            const float h = std::fmod(hue + 4.0f - 2.0f * float(j) + 6.0f, 6.0f);
            c[size_t(j)] = std::clamp(std::fabs(h - 3.0f) - 1.0f, 0.0f, 1.0f) * length;
          }
          put(i, c);
        } else if (n[3 * i] != 0 || n[3 * i + 1] != 0 || n[3 * i + 2] != 0) {
          put(i, {(n[3 * i] * scale + 1) / 2, (n[3 * i + 1] * scale + 1) / 2, (n[3 * i + 2] * scale + 1) / 2});
        }
      }
      return rgb;
    }
    if (channel.dtype == DType::i32) {  // object ids: hues far apart, black for none
      const int32_t* id = channel.data<int32_t>();
      for (size_t i = 0; i < pixels; ++i)
        if (id[i] >= 0) put(i, turbo(float(std::fmod(0.15 + 0.618034 * id[i], 1.0))));
      return rgb;
    }
    std::vector<float> v(pixels);
    for (size_t i = 0; i < pixels; ++i)
      v[i] = channel.dtype == DType::f32 ? channel.data<float>()[i] : float(channel.data<uint8_t>()[i]);
    if (name == channel::valid.name) {
      for (size_t i = 0; i < pixels; ++i)
        if (v[i] != 0) put(i, {1, 1, 1});
      return rgb;
    }
    float lo = 0, hi = 1;
    if (is_distance(name)) {
      hi = float(c_.unambiguous_range_m);
    } else if (channel::phase.names(name)) {
      float m = 0;
      for (float x : v) m = std::max(m, std::fabs(x));
      lo = -m, hi = m;
    } else if (name != channel::reflectivity.name) {
      lo = *std::min_element(v.begin(), v.end());
      hi = *std::max_element(v.begin(), v.end());
    }
    const float scale = hi > lo ? 1.0f / (hi - lo) : 0.0f;
    for (size_t i = 0; i < pixels; ++i)
      if (!(is_distance(name) && v[i] == 0)) put(i, turbo((v[i] - lo) * scale));  // 0 m: nothing measured
    return rgb;
  }

  ExportContext c_;
};

}  // namespace

FormatInfo preview_format() {
  return {"preview",
          "OUTDIR/preview/<channel>/<frame>.png: a colour-mapped (turbo) 8-bit picture of every selected channel",
          [](const ExportContext& c, const FormatOptions&) { return std::make_unique<Preview>(c); }};
}

}  // namespace tof
