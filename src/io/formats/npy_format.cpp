// npy (the default): OUTDIR/<channel>/<frame:06d>.npy for every selected channel.
#include "tof/io/atomic_file.h"
#include "tof/io/format.h"
#include "tof/core/npy.h"

namespace tof {
namespace {

class Npy final : public OutputFormat {
 public:
  explicit Npy(ExportContext context) : c_(std::move(context)) {}
  std::vector<std::string> folders() const override { return c_.channels; }
  std::vector<std::string> files(int frame_index) const override {
    std::vector<std::string> out;
    for (const auto& name : c_.channels) out.push_back(frame_file(name, frame_index, "npy"));
    return out;
  }
  void write(const Frame& frame) const override {
    for (const auto& name : c_.channels) {
      const Channel& channel = frame.channels.at(name);
      // The header, then the channel's bytes from where they lie (x86-64 is little-endian:
      // they are already in .npy order), without copying 1.2 MB a VGA channel into one string.
      write_file_atomically(c_.root + "/" + frame_file(name, frame.index, "npy"),
                            {npy_header(channel), std::string_view(reinterpret_cast<const char*>(channel.bytes.data()),
                                                                   channel.bytes.size())});
    }
  }

 private:
  ExportContext c_;
};

}  // namespace

FormatInfo npy_format() {
  return {"npy", "OUTDIR/<channel>/<frame>.npy per selected channel (numpy's format; the default)",
          [](const ExportContext& c, const FormatOptions&) { return std::make_unique<Npy>(c); }};
}

}  // namespace tof
