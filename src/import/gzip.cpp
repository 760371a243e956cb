#include <zlib.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>

#include "tof/core/error.h"
#include <fmt/format.h>

#include "model_screen.h"
#include "tof/import/model_loader.h"

namespace tof {

std::string read_maybe_gzipped(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw InputError(SourceLoc{path}, "no such file");
  if (std::filesystem::is_directory(path, ec)) throw InputError(SourceLoc{path}, "is a directory, not a model file");
  if (!std::filesystem::is_regular_file(path, ec))  // gzopen would block on a FIFO
    throw InputError(SourceLoc{path}, "is not a regular file");
  // A bomb is refused by its ratio long before the total cap: deflate reaches about 1000:1 on
  // hostile input, real scene files 3 to 20. Past a floor of 32 MB, more than 50 times the
  // compressed size (50 x) is refused, unless TOFSIM_MAX_DECOMPRESSED_MB names a limit explicitly.
  const size_t compressed = size_t(std::filesystem::file_size(path, ec));
  const char* explicit_limit = std::getenv("TOFSIM_MAX_DECOMPRESSED_MB");
  const bool ratio_cap = !(explicit_limit && *explicit_limit);
  const size_t ratio_limit = std::max(size_t(32) << 20, 50 * compressed);
  // gzread passes plain files through unchanged, so one path reads both.
  gzFile file = gzopen(path.c_str(), "rb");
  if (!file) throw InputError(SourceLoc{path}, "cannot open the file");
  const size_t limit = max_decompressed_bytes();
  std::string data;
  static thread_local char buffer[1 << 20];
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
    if (ratio_cap && data.size() > ratio_limit) {
      gzclose(file);
      throw InputError(SourceLoc{path}, fmt::format("inflates to more than 50 times its {} bytes (over {} MB): a "
                                                    "damaged or hostile file; TOFSIM_MAX_DECOMPRESSED_MB=N allows "
                                                    "up to N MB whatever the ratio",
                                                    compressed, ratio_limit >> 20));
    }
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
