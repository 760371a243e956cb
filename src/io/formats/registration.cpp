// The output formats, in the order --help lists them: one file per format beside this one.
#include "tof/io/format.h"

#include <fmt/format.h>

namespace tof {

FormatInfo npy_format();
FormatInfo exr_format();
FormatInfo png16_format();
FormatInfo ply_format();
FormatInfo preview_format();

const std::vector<FormatInfo>& output_formats() {
  static const std::vector<FormatInfo> formats = {npy_format(), exr_format(), png16_format(), ply_format(),
                                                  preview_format()};
  return formats;
}

const FormatInfo* find_format(const std::string& name) {
  for (const FormatInfo& f : output_formats())
    if (f.name == name) return &f;
  return nullptr;
}

std::string frame_file(const std::string& folder, int frame_index, const std::string& extension) {
  return fmt::format("{}/{:06d}.{}", folder, frame_index, extension);
}

}  // namespace tof
