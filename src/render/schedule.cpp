#include "tof/render/schedule.h"

#include <cmath>

namespace tof {

FrameTiming frame_timing(const SensorDesc& sensor, const SequenceDesc& sequence, int frame_index) {
  FrameTiming f;
  f.index = frame_index;
  f.start_time_s = sequence.start_time_s + frame_index / sensor.frame_rate_hz;
  for (int i = 0; i < sensor.phases; ++i) {
    Exposure e;
    e.modulation_frequency_hz = sensor.modulation_frequency_hz;
    e.phase_offset_rad = 2.0 * M_PI * i / sensor.phases;
    e.start_time_s = f.start_time_s + i * (sensor.exposure_time_s + sensor.readout_time_s);
    e.duration_s = sensor.exposure_time_s;
    f.exposures.push_back(e);
  }
  const Exposure& last = f.exposures.back();
  f.gt_time_s = 0.5 * (f.exposures.front().start_time_s + last.start_time_s + last.duration_s);
  return f;
}

}  // namespace tof
