#pragma once
// Progress of a render on stderr: on a terminal one line kept up to date (frames done,
// frames/s, ETA); elsewhere (a log file, a batch job) a line every few seconds.
#include <chrono>
#include <cstdio>
#include <functional>
#include <string>

namespace tof {

class Progress {
 public:
  using Clock = std::function<double()>;  // seconds, monotonic
  // `total`: frames this run will render; `terminal`: whether `out` is one.
  Progress(int total, bool terminal, std::FILE* out, Clock clock = steady_seconds, double interval_s = 5.0);
  void frame_done();
  // Ends the terminal line.
  void finish();
  // "12/100 frames, 3.4 frames/s, ETA 26 s"
  std::string status() const;

  static double steady_seconds();

 private:
  int total_, done_ = 0;
  bool terminal_;
  std::FILE* out_;
  Clock clock_;
  double interval_s_, started_s_, last_print_s_;
  bool printed_ = false;
};

}  // namespace tof
