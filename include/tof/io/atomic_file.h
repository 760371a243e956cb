#pragma once
// Files that are complete or absent: written under a temporary name in the same folder and
// renamed into place once everything is on disk.
#include <initializer_list>
#include <string>
#include <string_view>

namespace tof {

// Writes `bytes` to `path` atomically; throws RuntimeError (with the path and errno text) on
// any failure, leaving no temporary file behind.
void write_file_atomically(const std::string& path, std::string_view bytes);
// The same for a file made of pieces in order (a header and an image's bytes where they lie),
// written with writev, without first joining them.
void write_file_atomically(const std::string& path, std::initializer_list<std::string_view> pieces);

// For a writer that needs a file name of its own (a library that opens the file itself):
// write to temporary_path(), then commit() renames it to the final path. A file never
// committed is removed.
class AtomicFile {
 public:
  explicit AtomicFile(std::string path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  const std::string& temporary_path() const { return temporary_; }
  void commit();  // throws RuntimeError when the rename fails

 private:
  std::string path_, temporary_;
  bool committed_ = false;
};

}  // namespace tof
