#pragma once
// A scratch file per fuzzing process, for loaders that read files.
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <string>

namespace tof::fuzz {

inline std::string write_scratch(const std::string& extension, const void* data, size_t size) {
  static const std::string dir = [] {
    auto d = std::filesystem::temp_directory_path() / ("tofsim-fuzz-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d.string();
  }();
  const std::string path = dir + "/input" + extension;
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) __builtin_trap();
  std::fwrite(data, 1, size, f);
  std::fclose(f);
  return path;
}

}  // namespace tof::fuzz
