#include "tof/io/folder_lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <fmt/format.h>

#include "tof/core/error.h"

namespace tof {

FolderLock::FolderLock(const std::string& path, Mode mode) {
  fd_ = ::open(path.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd_ < 0) throw RuntimeError(fmt::format("{}: cannot open the output folder: {}", path, std::strerror(errno)));
  int result;
  do result = ::flock(fd_, (mode == Mode::exclusive ? LOCK_EX : LOCK_SH) | LOCK_NB);
  while (result != 0 && errno == EINTR);
  if (result != 0) {
    const int e = errno;
    ::close(fd_);
    fd_ = -1;
    if (e == EWOULDBLOCK)
      throw InputError(
          fmt::format("{}: another tofsim run is writing into this folder (it holds the folder's lock); "
                      "wait for it or choose another folder",
                      path));
    throw RuntimeError(fmt::format("{}: cannot lock the output folder: {}", path, std::strerror(e)));
  }
}

FolderLock::~FolderLock() {
  if (fd_ >= 0) ::close(fd_);  // releases the lock
}

FolderLock::FolderLock(FolderLock&& other) noexcept : fd_(other.fd_) { other.fd_ = -1; }

}  // namespace tof
