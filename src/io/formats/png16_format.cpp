// png16: the measured distance and depth as 16-bit grey PNGs, OUTDIR/<channel>/<frame>.png,
// in millimetres (rounded, at most 65535), 0 where the pixel is not valid.
#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "tof/core/error.h"
#include "tof/io/atomic_file.h"
#include "tof/io/format.h"
#include "tof/io/png.h"
#include "tof/core/channel_id.h"

namespace tof {
namespace {

class Png16 final : public OutputFormat {
 public:
  Png16(ExportContext context, std::vector<std::string> channels)
      : c_(std::move(context)), channels_(std::move(channels)) {}
  std::vector<std::string> folders() const override { return channels_; }
  std::vector<std::string> files(int frame_index) const override {
    std::vector<std::string> out;
    for (const auto& name : channels_) out.push_back(frame_file(name, frame_index, "png"));
    return out;
  }
  void write(const Frame& frame) const override {
    const uint8_t* valid = frame.find(channel::valid);
    for (const auto& name : channels_) {
      const Channel& channel = frame.channels.at(name);
      const float* metres = channel.data<float>();
      std::vector<uint16_t> mm(channel.element_count());
      for (size_t i = 0; i < mm.size(); ++i) {
        const bool usable = (!valid || valid[i]) && std::isfinite(metres[i]) && metres[i] > 0;
        mm[i] = usable ? uint16_t(std::min(65535.0, std::round(double(metres[i]) * 1000.0))) : 0;
      }
      write_file_atomically(c_.root + "/" + frame_file(name, frame.index, "png"),
                            encode_png_gray16(channel.width, channel.height, mm));
    }
  }

 private:
  ExportContext c_;
  std::vector<std::string> channels_;
};

}  // namespace

FormatInfo png16_format() {
  return {"png16", "OUTDIR/distance/<frame>.png and OUTDIR/depth/<frame>.png: uint16 millimetres, 0 where not valid",
          [](const ExportContext& c, const FormatOptions&) {
            std::vector<std::string> channels;
            for (const char* name : {channel::distance.name, channel::depth.name})
              if (std::find(c.channels.begin(), c.channels.end(), name) != c.channels.end()) channels.push_back(name);
            if (channels.empty())
              throw InputError(
                  fmt::format("--format png16 writes the distance and depth channels, and --channels "
                              "selects neither ({})",
                              fmt::join(c.channels, ",")));
            return std::make_unique<Png16>(c, channels);
          }};
}

}  // namespace tof
