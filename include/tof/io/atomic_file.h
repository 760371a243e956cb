#pragma once
// Files that are complete or absent: written under a temporary name in the same folder and
// renamed into place once everything is on disk.
#include <string>
#include <string_view>

namespace tof {

// Writes `bytes` to `path` atomically; throws RuntimeError (with the path and errno text) on
// any failure, leaving no temporary file behind.
void write_file_atomically(const std::string& path, std::string_view bytes);

}  // namespace tof
