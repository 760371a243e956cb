#include "isolated_import.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <new>
#include <thread>

#include <fmt/format.h>

#include "model_serialization.h"
#include "tof/core/error.h"
#include "tof/core/stop.h"

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define TOF_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || __has_feature(memory_sanitizer)
#define TOF_SANITIZED 1
#endif
#endif

namespace tof {
namespace {

bool g_in_child = false;

// What the child reports, first byte of the memory file.
enum Outcome : char { kModel = 'M', kAnimatedModel = 'A', kInputError = 'E', kOutOfMemory = 'O', kFailure = 'F' };

double env_number(const char* name, double fallback, double min) {
  const char* text = std::getenv(name);
  if (!text || !*text) return fallback;
  char* end = nullptr;
  const double v = std::strtod(text, &end);
  if (end == text || *end || !(v >= min) || !std::isfinite(v))
    throw InputError(fmt::format("{}={}: expected a number of at least {:g}", name, text, min));
  return v;
}

double physical_memory_mb() {
  return double(sysconf(_SC_PHYS_PAGES)) * double(sysconf(_SC_PAGE_SIZE)) / (1 << 20);
}

#ifndef TOF_SANITIZED
// The process's current address-space size, from /proc/self/statm (pages).
double address_space_mb() {
  std::ifstream statm("/proc/self/statm");
  double pages = 0;
  statm >> pages;
  return pages * double(sysconf(_SC_PAGE_SIZE)) / (1 << 20);
}
#endif

void write_all(int fd, const char* data, size_t n) {
  while (n) {
    const ssize_t w = ::write(fd, data, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      ::_exit(3);
    }
    data += w;
    n -= size_t(w);
  }
}

void report(int fd, Outcome outcome, const std::string& body) {
  write_all(fd, reinterpret_cast<const char*>(&outcome), 1);
  write_all(fd, body.data(), body.size());
}

// An InputError as text: file, line, column, message (each on a line of its own, the
// message last since it may hold anything).
std::string encode_error(const InputError& e) {
  return fmt::format("{}\n{}\n{}\n{}", e.loc().file, e.loc().line, e.loc().column, e.message());
}

InputError decode_error(const std::string& text) {
  size_t a = text.find('\n'), b = text.find('\n', a + 1), c = text.find('\n', b + 1);
  if (c == std::string::npos) return InputError("the model importer's error is damaged");
  SourceLoc loc{text.substr(0, a), std::atoi(text.substr(a + 1, b - a - 1).c_str()),
                std::atoi(text.substr(b + 1, c - b - 1).c_str())};
  return InputError(loc, text.substr(c + 1));
}

[[noreturn]] void run_child(int result_fd, int done_fd, const std::function<Model()>& import,
                            const ImportLimits& limits) {
  g_in_child = true;
  ::prctl(PR_SET_PDEATHSIG, SIGKILL);  // never outlive tofsim
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  const rlimit no_core{0, 0};
  ::setrlimit(RLIMIT_CORE, &no_core);  // a crash is reported, not dumped
#ifndef TOF_SANITIZED  // sanitizers reserve terabytes of address space
  if (limits.memory_mb > 0) {
    const rlim_t bytes = rlim_t((address_space_mb() + limits.memory_mb) * (1 << 20));
    const rlimit memory{bytes, bytes};
    ::setrlimit(RLIMIT_AS, &memory);
  }
#endif
  try {
    Model model = import();
    report(result_fd, model.animation ? kAnimatedModel : kModel, "");
    if (!write_meshes(result_fd, model)) ::_exit(3);
  } catch (const InputError& e) {
    report(result_fd, kInputError, encode_error(e));
  } catch (const std::bad_alloc&) {
    report(result_fd, kOutOfMemory, "");
  } catch (const std::exception& e) {
    report(result_fd, kFailure, e.what());
  } catch (...) {
    report(result_fd, kFailure, "an unknown exception");
  }
  // The result is whole: the parent may go on while this process's memory is torn down.
  write_all(done_fd, "R", 1);
  ::_exit(0);  // no atexit handlers, no destructors of the parent's objects, no stdio flush
}

// The child's result, mapped (no copy: the meshes are copied once, into their arrays).
class MappedResult {
 public:
  explicit MappedResult(int fd) {
    struct stat st {};
    if (::fstat(fd, &st) != 0) throw RuntimeError(fmt::format("model import: {}", std::strerror(errno)));
    size_ = size_t(st.st_size);
    if (size_ == 0) return;
    data_ = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
    if (data_ == MAP_FAILED) {
      data_ = nullptr;
      throw RuntimeError(fmt::format("model import: cannot map the result: {}", std::strerror(errno)));
    }
  }
  ~MappedResult() {
    if (data_) ::munmap(data_, size_);
  }
  MappedResult(const MappedResult&) = delete;
  MappedResult& operator=(const MappedResult&) = delete;
  std::string_view bytes() const { return {static_cast<const char*>(data_), data_ ? size_ : 0}; }

 private:
  void* data_ = nullptr;
  size_t size_ = 0;
};

struct Fd {
  int fd = -1;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};

}  // namespace

bool in_import_child() { return g_in_child; }

bool sanitized_build() {
#ifdef TOF_SANITIZED
  return true;
#else
  return false;
#endif
}

ImportLimits import_limits() {
  ImportLimits limits;
  limits.timeout_s = env_number("TOFSIM_IMPORT_TIMEOUT_S", 600, 0.001);
  limits.memory_mb = env_number("TOFSIM_IMPORT_MEMORY_MB", 0.75 * physical_memory_mb(), 1);
  const char* isolation = std::getenv("TOFSIM_IMPORT_ISOLATION");
  limits.isolated = !(isolation && std::string(isolation) == "0");
  return limits;
}

Model import_isolated(const std::string& path, const std::string& importer_name, const std::function<Model()>& import,
                      const std::function<void()>& screen, const ImportLimits& limits) {
  if (!limits.isolated || g_in_child) {
    screen();
    return import();
  }
  Fd result{::memfd_create("tofsim-import", MFD_CLOEXEC)};
  if (result.fd < 0) throw RuntimeError(fmt::format("model import: memfd_create: {}", std::strerror(errno)));
  int alive[2];  // the child holds the write end: one byte when its result is whole, EOF when it dies
  if (::pipe2(alive, O_CLOEXEC) != 0) throw RuntimeError(fmt::format("model import: pipe: {}", std::strerror(errno)));
  Fd alive_read{alive[0]};
  std::fflush(nullptr);  // nothing buffered is written twice
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(alive[1]);
    throw RuntimeError(fmt::format("model import: fork: {}", std::strerror(errno)));
  }
  if (pid == 0) {
    ::close(alive[0]);
    run_child(result.fd, alive[1], import, limits);
  }
  ::close(alive[1]);
  bool reaped = false;
  auto stop_child = [&] {
    if (reaped) return;
    ::kill(pid, SIGKILL);
    while (::waitpid(pid, nullptr, 0) < 0 && errno == EINTR) {
    }
    reaped = true;
  };
  struct Reap {
    std::function<void()> fn;
    ~Reap() { fn(); }
  } reap{stop_child};

  screen();  // on the other core while the child reads; throws (and reaps) on a finding

  using clock = std::chrono::steady_clock;
  const auto deadline = clock::now() + std::chrono::duration<double>(limits.timeout_s);
  for (;;) {
    if (stop_requested()) {
      stop_child();
      throw Cancelled();
    }
    if (clock::now() > deadline)
      throw InputError(SourceLoc{path}, fmt::format("reading the file took longer than {:g} s (TOFSIM_IMPORT_TIMEOUT_S); "
                                                    "it may be malformed (the {} reader hangs on some damaged files)",
                                                    limits.timeout_s, importer_name));
    pollfd p{alive_read.fd, POLLIN, 0};
    if (::poll(&p, 1, 50) > 0) break;  // the child's result is whole, or it died
  }
  char done = 0;
  ssize_t got;
  do got = ::read(alive_read.fd, &done, 1);
  while (got < 0 && errno == EINTR);
  if (got == 1 && done == 'R') {
    // The child tears its memory down while this process reads the result; reaped later.
    reaped = true;
    std::thread([pid] {
      while (::waitpid(pid, nullptr, 0) < 0 && errno == EINTR) {
      }
    }).detach();
  } else {
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    reaped = true;
    if (stop_requested()) throw Cancelled();
    if (WIFSIGNALED(status)) {
      const int signal = WTERMSIG(status);
      throw InputError(SourceLoc{path},
                       fmt::format("the {} reader crashed on this file ({}: {}); it is malformed or uses something "
                                   "the reader cannot handle",
                                   importer_name, sigabbrev_np(signal) ? fmt::format("SIG{}", sigabbrev_np(signal)) : "signal",
                                   strsignal(signal)));
    }
    throw InputError(SourceLoc{path}, fmt::format("the {} reader stopped without a result (exit status {}); the file "
                                                  "is probably malformed",
                                                  importer_name, WIFEXITED(status) ? WEXITSTATUS(status) : -1));
  }
  const MappedResult mapped(result.fd);
  const std::string_view bytes = mapped.bytes();
  if (bytes.empty()) throw InputError(SourceLoc{path}, "the model importer's result is damaged");
  const std::string_view body = bytes.substr(1);
  switch (Outcome(bytes[0])) {
    case kModel: return read_meshes(body);
    case kAnimatedModel: return import();  // the child read it through: safe here
    case kInputError: throw decode_error(std::string(body));
    case kOutOfMemory:
      throw InputError(SourceLoc{path}, fmt::format("reading the file needs more than {:.0f} MB of memory "
                                                    "(TOFSIM_IMPORT_MEMORY_MB)",
                                                    limits.memory_mb));
    case kFailure: throw RuntimeError(fmt::format("{}: {}", path, std::string(body)));
  }
  throw InputError(SourceLoc{path}, "the model importer's result is damaged");
}

}  // namespace tof
