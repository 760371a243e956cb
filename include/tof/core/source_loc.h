#pragma once
// Where a value came from: a scene file position, or a command-line override.
#include <string>

namespace tof {

struct SourceLoc {
  std::string file;  // path as the user gave it, or an override's origin ("--set KEY=VALUE")
  int line = 0;      // 1-based; 0 when the origin has no lines (command line)
  int column = 0;    // 1-based

  // "FILE:LINE:COL", or just "FILE" when there is no line.
  std::string str() const;
  bool empty() const { return file.empty(); }
  // Whether it names an override (--set, --unset, or Python's overrides['KEY']) rather than a
  // place in a file.
  bool is_override() const {
    return file.rfind("--set ", 0) == 0 || file.rfind("--unset ", 0) == 0 || file.rfind("overrides['", 0) == 0;
  }
};

}  // namespace tof
