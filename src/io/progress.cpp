#include "tof/io/progress.h"

#include <cmath>

#include <fmt/format.h>

namespace tof {

double Progress::steady_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

Progress::Progress(int total, bool terminal, std::FILE* out, Clock clock, double interval_s)
    : total_(total), terminal_(terminal), out_(out), clock_(std::move(clock)), interval_s_(interval_s) {
  started_s_ = last_print_s_ = clock_();
}

std::string Progress::status() const {
  const double elapsed = clock_() - started_s_;
  if (done_ == 0 || elapsed <= 0) return fmt::format("{}/{} frames", done_, total_);
  const double rate = done_ / elapsed;
  const double eta = (total_ - done_) / rate;
  const long seconds = std::lround(eta);
  const std::string eta_text = seconds >= 3600
                                   ? fmt::format("{}:{:02d}:{:02d}", seconds / 3600, seconds / 60 % 60, seconds % 60)
                               : seconds >= 60 ? fmt::format("{}:{:02d}", seconds / 60, seconds % 60)
                                               : fmt::format("{} s", seconds);
  return fmt::format("{}/{} frames, {:.3g} frames/s, ETA {}", done_, total_, rate, eta_text);
}

void Progress::frame_done() {
  ++done_;
  const double now = clock_();
  // On a terminal at most ten updates a second; elsewhere one line per interval.
  const double every = terminal_ ? 0.1 : interval_s_;
  if (now - last_print_s_ < every && done_ < total_) return;
  last_print_s_ = now;
  if (terminal_)
    std::fprintf(out_, "\r\033[Ktofsim: %s", status().c_str());
  else
    std::fprintf(out_, "tofsim: %s\n", status().c_str());
  std::fflush(out_);
  printed_ = true;
}

void Progress::finish() {
  if (terminal_ && printed_) {
    std::fputc('\n', out_);
    std::fflush(out_);
  }
  printed_ = false;
}

}  // namespace tof
