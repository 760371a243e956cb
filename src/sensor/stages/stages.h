#pragma once
// Each built-in stage's registration function, defined in the stage's own file.
#include <string>

#include <fmt/format.h>

#include "tof/core/channel_id.h"
#include "tof/core/constants.h"
#include "tof/render/lens.h"
#include "tof/render/sample_buffer.h"
#include "tof/scene/scene_desc.h"
#include "tof/sensor/registry.h"
#include "tof/sensor/schedule.h"

namespace tof {

// Calls fn(tap data, phase image, tap) for both taps of every phase image of the frame.
template <class Fn>
void for_each_tap(const StageContext& ctx, Frame& frame, Fn&& fn) {
  for (size_t i = 0; i < ctx.timing->exposures.size(); ++i)
    for (int tap = 0; tap < 2; ++tap) fn(frame.at(tap == 0 ? channel::tap_a : channel::tap_b, i), i, tap);
}

void register_radiometry(StageRegistry& r);
void register_correlation(StageRegistry& r);
void register_shot_noise(StageRegistry& r);
void register_read_noise(StageRegistry& r);
void register_saturation(StageRegistry& r);
void register_demodulation(StageRegistry& r);
void register_fixed_pattern(StageRegistry& r);
void register_adc(StageRegistry& r);
void register_distance_noise(StageRegistry& r);
void register_transient(StageRegistry& r);
void register_pixel_delay(StageRegistry& r);
void register_lens_scatter(StageRegistry& r);
void register_crosstalk(StageRegistry& r);
void register_subframe_average(StageRegistry& r);
void register_expression(StageRegistry& r);
void register_kinect_v2_decoding(StageRegistry& r);
void register_indirect_filter(StageRegistry& r);
// The Kinect v2's 11-bit companded raw value nearest to `raw` (the kinect_v2_decoding stage's
// ADC; here for its test).
float kinect_v2_companded(float raw);

}  // namespace tof
