#pragma once
// The acquisition schedule (the paper's timer unit): when each frame and each phase image
// is exposed. A schedule is data, so that other sensors are other schedules.
#include <cstdint>
#include <vector>

#include "tof/scene/scene_desc.h"

namespace tof {

struct Exposure {
  double modulation_frequency_hz = 0;
  double phase_offset_rad = 0;
  double start_time_s = 0;
  double duration_s = 0;
  std::vector<double> sample_times_s;  // temporal samples, inside [start, start + duration)
  // The middle of the exposure: the time its camera pose is given for (meta.json, Python).
  double middle_time_s() const { return start_time_s + 0.5 * duration_s; }
};

struct FrameTiming {
  int index = 0;
  double start_time_s = 0;
  double gt_time_s = 0;  // middle of the acquisition: first exposure start to last exposure end
  std::vector<Exposure> exposures;
};

// Frame k starts at start_time_s + k / frame_rate_hz. Without explicit exposures, phase image
// i integrates over [t_k + i (T_exp + T_read), + T_exp] with offset 2 pi i / N; with them,
// each `[[exposure]]` is placed at its start after t_k. Temporal samples sit at (j + 0.5) / T
// of each exposure, or jittered within their strata from the seed.
FrameTiming frame_timing(const SceneDesc& scene, int frame_index, uint64_t seed = 0);

// Distances repeat every c / (2 f) for one modulation frequency, and every c / (2 gcd(f)) for
// several (frequencies rounded to whole hertz).
double unambiguous_range_m(const std::vector<double>& frequencies_hz);
// The same for a scene's schedule ([[exposure]] frequencies, or the sensor's one).
double unambiguous_range_m(const SceneDesc& scene);

}  // namespace tof
