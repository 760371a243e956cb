#pragma once
// One exception type for everything the user can fix (scene, arguments, model files).
// main(), the Python module and the viewer turn it into exit status 2 or a message.
#include <stdexcept>
#include <string>

#include "tof/core/source_loc.h"

namespace tof {

class InputError : public std::runtime_error {
 public:
  InputError(SourceLoc loc, const std::string& message);
  explicit InputError(const std::string& message) : InputError(SourceLoc{}, message) {}

  const SourceLoc& loc() const { return loc_; }
  // The message without the location prefix.
  const std::string& message() const { return message_; }

 private:
  SourceLoc loc_;
  std::string message_;
};

// Failures that are not the user's input: I/O, out of memory, library errors. Exit status 1.
class RuntimeError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A render stopped on request (SIGINT / SIGTERM) before it finished; nothing of it is kept.
class Cancelled : public std::runtime_error {
 public:
  Cancelled() : std::runtime_error("cancelled") {}
};

}  // namespace tof
