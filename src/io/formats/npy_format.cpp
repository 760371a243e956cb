// npy (the default): OUTDIR/<channel>/<frame:06d>.npy for every selected channel.
#include "tof/io/atomic_file.h"
#include "tof/io/format.h"
#include "tof/io/npy.h"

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
    for (const auto& name : c_.channels)
      write_file_atomically(c_.root + "/" + frame_file(name, frame.index, "npy"), encode_npy(frame.channels.at(name)));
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
