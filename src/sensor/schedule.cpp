#include "tof/sensor/schedule.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include "tof/core/constants.h"
#include "tof/core/random.h"

namespace tof {

FrameTiming frame_timing(const SceneDesc& scene, int frame_index, uint64_t seed) {
  const SensorDesc& sensor = scene.sensor;
  FrameTiming f;
  f.index = frame_index;
  f.start_time_s = scene.sequence.start_time_s + frame_index / sensor.frame_rate_hz;
  // The description's schedule is explicit (the reader made it from [sensor] where the scene
  // gave none).
  if (scene.exposures.empty()) throw std::logic_error("frame_timing: a scene description without its schedule");
  for (const ExposureDesc& d : scene.exposures) {
    Exposure e;
    e.modulation_frequency_hz = d.modulation_frequency_hz;
    e.phase_offset_rad = d.phase_offset_rad;
    e.start_time_s = f.start_time_s + d.start_s;
    e.duration_s = d.duration_s;
    f.exposures.push_back(e);
  }
  const int samples = scene.sampling.temporal;
  for (size_t i = 0; i < f.exposures.size(); ++i) {
    Exposure& e = f.exposures[i];
    for (int j = 0; j < samples; ++j) {
      const double within = scene.sampling.jitter ? random_uniform(seed, uint64_t(RandomStream::temporal_jitter),
                                                                   uint64_t(frame_index), i, j)
                                                  : 0.5;
      e.sample_times_s.push_back(e.start_time_s + (j + within) / samples * e.duration_s);
    }
  }
  const Exposure& last = f.exposures.back();
  f.gt_time_s = 0.5 * (f.exposures.front().start_time_s + last.start_time_s + last.duration_s);
  if (scene.sequence.time_origin == TimeOrigin::ground_truth) {
    // The same schedule, earlier by the ground truth's offset into it (the same for every
    // frame), so that gt_time_s is the frame's nominal time.
    const double nominal_s = scene.sequence.start_time_s + frame_index / sensor.frame_rate_hz;
    const double shift_s = f.gt_time_s - nominal_s;
    f.start_time_s -= shift_s;
    for (Exposure& e : f.exposures) {
      e.start_time_s -= shift_s;
      for (double& t : e.sample_times_s) t -= shift_s;
    }
    f.gt_time_s = nominal_s;
  }
  return f;
}

double unambiguous_range_m(const std::vector<double>& frequencies_hz) {
  if (frequencies_hz.size() == 1) return kSpeedOfLight_m_s / (2 * frequencies_hz[0]);
  uint64_t g = 0;
  for (double f : frequencies_hz) g = std::gcd(g, uint64_t(std::llround(f)));
  return kSpeedOfLight_m_s / (2 * double(g));
}

double unambiguous_range_m(const SceneDesc& scene) { return unambiguous_range_m(scene.modulation_frequencies_hz()); }

}  // namespace tof
