#pragma once
// Helpers for tests: a scratch folder and file writing.
#include <string>

namespace tof::test {

// A fresh folder under the system's temp directory, removed when the object goes.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  const std::string& path() const { return path_; }
  // Writes `text` to path()/name (creating folders) and returns the full path.
  std::string write(const std::string& name, const std::string& text) const;

 private:
  std::string path_;
};

// RFC 4648 base64 (for data: URIs in test glTF files).
std::string base64(const std::string& bytes);

// Runs `fn`, expects an InputError, and returns its full message ("FILE:LINE:COL: error: ...").
template <class Fn>
std::string input_error_of(Fn&& fn);

}  // namespace tof::test

#include <gtest/gtest.h>

#include "tof/core/error.h"

template <class Fn>
std::string tof::test::input_error_of(Fn&& fn) {
  try {
    fn();
  } catch (const tof::InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected an InputError";
  return {};
}
