#pragma once
// Where a value came from: a scene file position, or a command-line override.
#include <string>

namespace tof {

struct SourceLoc {
  std::string file;  // path as the user gave it, or "--set KEY=VALUE" for overrides
  int line = 0;      // 1-based; 0 when the origin has no lines (command line)
  int column = 0;    // 1-based

  // "FILE:LINE:COL", or just "FILE" when there is no line.
  std::string str() const;
  bool empty() const { return file.empty(); }
};

}  // namespace tof
