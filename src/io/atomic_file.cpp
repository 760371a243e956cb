#include "tof/io/atomic_file.h"

#include <fcntl.h>
#include <sys/uio.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <climits>
#include <cstdio>
#include <cstring>
#include <vector>

#include <fmt/format.h>

#include "tof/core/error.h"

namespace tof {

namespace {

// Hidden, and unique per process and call, so that concurrent writers never collide.
std::string temporary_name(const std::string& path) {
  static std::atomic<unsigned> counter{0};
  const auto slash = path.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "" : path.substr(0, slash + 1);
  const std::string base = slash == std::string::npos ? path : path.substr(slash + 1);
  return fmt::format("{}.{}.tmp{}.{}", dir, base, ::getpid(), counter++);
}

}  // namespace

AtomicFile::AtomicFile(std::string path) : path_(std::move(path)), temporary_(temporary_name(path_)) {}

AtomicFile::~AtomicFile() {
  if (!committed_) ::unlink(temporary_.c_str());
}

void AtomicFile::commit() {
  if (::rename(temporary_.c_str(), path_.c_str()) != 0) {
    const int e = errno;
    ::unlink(temporary_.c_str());
    committed_ = true;  // nothing left to remove
    throw RuntimeError(fmt::format("{}: cannot rename into place: {}", path_, std::strerror(e)));
  }
  committed_ = true;
}

void write_file_atomically(const std::string& path, std::string_view bytes) { write_file_atomically(path, {bytes}); }

void write_file_atomically(const std::string& path, std::initializer_list<std::string_view> pieces) {
  const std::string temp = temporary_name(path);
  auto fail = [&](const char* what) {
    int e = errno;
    ::unlink(temp.c_str());
    throw RuntimeError(fmt::format("{}: {}: {}", path, what, std::strerror(e)));
  };
  int fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail("cannot create");
  std::vector<iovec> left;
  for (std::string_view piece : pieces)
    if (!piece.empty()) left.push_back({const_cast<char*>(piece.data()), piece.size()});
  // writev may write less than asked (a signal, a full disk's last blocks): go on after it.
  size_t first = 0;
  while (first < left.size()) {
    const ssize_t n = ::writev(fd, left.data() + first, int(std::min<size_t>(left.size() - first, IOV_MAX)));
    if (n < 0) {
      if (errno == EINTR) continue;
      ::close(fd);
      fail("cannot write");
    }
    size_t written = static_cast<size_t>(n);
    while (first < left.size() && written >= left[first].iov_len) written -= left[first++].iov_len;
    if (first < left.size()) {
      left[first].iov_base = static_cast<char*>(left[first].iov_base) + written;
      left[first].iov_len -= written;
    }
  }
  if (::close(fd) != 0) fail("cannot write");
  if (::rename(temp.c_str(), path.c_str()) != 0) fail("cannot rename into place");
}

}  // namespace tof
