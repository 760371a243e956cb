// npz: OUTDIR/npz/<frame:06d>.npz, every selected channel as <channel>.npy (the npy format's
// bytes) in one deflate-compressed ZIP archive per frame: numpy.load(path)["distance"].
#include <fmt/format.h>

#include "../zip_archive.h"
#include "tof/io/atomic_file.h"
#include "tof/io/format.h"
#include "tof/core/npy.h"

namespace tof {
namespace {

class Npz final : public OutputFormat {
 public:
  Npz(ExportContext context, const FormatOptions& options)
      : c_(std::move(context)), level_(std::stoi(options.at("compression_level"))) {}
  std::vector<std::string> folders() const override { return {"npz"}; }
  std::vector<std::string> files(int frame_index) const override { return {frame_file("npz", frame_index, "npz")}; }
  void write(const Frame& frame) const override {
    std::vector<ZipEntry> entries;
    for (const auto& name : c_.channels) entries.push_back({name + ".npy", encode_npy(frame.channels.at(name))});
    write_file_atomically(c_.root + "/" + frame_file("npz", frame.index, "npz"), zip_archive(entries, level_));
  }

 private:
  ExportContext c_;
  int level_;
};

}  // namespace

FormatInfo npz_format() {
  return {"npz",
          "OUTDIR/npz/<frame>.npz: every selected channel in one compressed archive per frame (numpy.load(path)[name])",
          [](const ExportContext& c, const FormatOptions& options) { return std::make_unique<Npz>(c, options); },
          {{.name = "compression_level",
            .default_value = "1",
            .min = 0,
            .max = 9,
            .summary = "deflate level: 0 stores, 1 fastest (the default), 9 smallest; lossless at every level"}}};
}

}  // namespace tof
