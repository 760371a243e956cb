#pragma once
// One writer per output folder: an advisory lock (flock) on the folder itself, so that no
// lock file is created and nothing is left behind when the process dies (the kernel drops
// the lock with the last descriptor).
#include <string>

namespace tof {

class FolderLock {
 public:
  // exclusive: a render (`tofsim render`, Python's write_meta); shared: the frame writers of
  // one distributed run (Python's write_frames on several workers), which may coexist with
  // each other but not with a render.
  enum class Mode { exclusive, shared };

  // Locks the existing folder `path` without waiting; throws InputError naming the folder
  // when another process holds a lock that conflicts with `mode`.
  FolderLock(const std::string& path, Mode mode);
  ~FolderLock();
  FolderLock(FolderLock&& other) noexcept;
  FolderLock& operator=(FolderLock&&) = delete;
  FolderLock(const FolderLock&) = delete;

 private:
  int fd_ = -1;
};

}  // namespace tof
