#include "tof/core/error.h"

#include <fmt/format.h>

namespace tof {

std::string SourceLoc::str() const {
  if (line <= 0) return file;
  return fmt::format("{}:{}:{}", file, line, column);
}

static std::string format_error(const SourceLoc& loc, const std::string& message) {
  if (loc.empty()) return "error: " + message;
  return fmt::format("{}: error: {}", loc.str(), message);
}

InputError::InputError(SourceLoc loc, const std::string& message)
    : std::runtime_error(format_error(loc, message)), loc_(std::move(loc)), message_(message) {}

}  // namespace tof
