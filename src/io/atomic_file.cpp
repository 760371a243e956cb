#include "tof/io/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>

#include <fmt/format.h>

#include "tof/core/error.h"

namespace tof {

void write_file_atomically(const std::string& path, std::string_view bytes) {
  static std::atomic<unsigned> counter{0};
  // Hidden, and unique per process and call, so that concurrent writers never collide.
  const auto slash = path.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "" : path.substr(0, slash + 1);
  const std::string base = slash == std::string::npos ? path : path.substr(slash + 1);
  const std::string temp = fmt::format("{}.{}.tmp{}.{}", dir, base, ::getpid(), counter++);
  auto fail = [&](const char* what) {
    int e = errno;
    ::unlink(temp.c_str());
    throw RuntimeError(fmt::format("{}: {}: {}", path, what, std::strerror(e)));
  };
  int fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail("cannot create");
  size_t done = 0;
  while (done < bytes.size()) {
    ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      ::close(fd);
      fail("cannot write");
    }
    done += static_cast<size_t>(n);
  }
  if (::close(fd) != 0) fail("cannot write");
  if (::rename(temp.c_str(), path.c_str()) != 0) fail("cannot rename into place");
}

}  // namespace tof
