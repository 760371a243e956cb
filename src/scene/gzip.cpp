#include <zlib.h>

#include <filesystem>

#include "tof/core/error.h"
#include <fmt/format.h>

#include "model_screen.h"
#include "tof/scene/model_loader.h"

namespace tof {

std::string read_maybe_gzipped(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw InputError(SourceLoc{path}, "no such file");
  if (std::filesystem::is_directory(path, ec)) throw InputError(SourceLoc{path}, "is a directory, not a model file");
  // gzread passes plain files through unchanged, so one path reads both.
  gzFile file = gzopen(path.c_str(), "rb");
  if (!file) throw InputError(SourceLoc{path}, "cannot open the file");
  const size_t limit = max_decompressed_bytes();
  std::string data;
  char buffer[1 << 16];
  for (;;) {
    int n = gzread(file, buffer, sizeof buffer);
    if (n < 0) {
      int code = 0;
      std::string why = gzerror(file, &code);
      gzclose(file);
      throw InputError(SourceLoc{path}, "cannot decompress the file: " + why);
    }
    if (n == 0) break;
    data.append(buffer, static_cast<size_t>(n));
    if (data.size() > limit) {
      gzclose(file);
      throw InputError(SourceLoc{path}, fmt::format("inflates to more than {} MB (TOFSIM_MAX_DECOMPRESSED_MB); a "
                                                    "damaged or hostile file, or raise the limit",
                                                    limit >> 20));
    }
  }
  gzclose(file);
  return data;
}

}  // namespace tof
