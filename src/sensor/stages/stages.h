#pragma once
// Each built-in stage's registration function, defined in the stage's own file.
#include "tof/sensor/registry.h"

namespace tof {

inline constexpr double kSpeedOfLight_m_s = 299792458.0;
inline constexpr double kPlanck_J_s = 6.62607015e-34;

void register_radiometry(StageRegistry& r);
void register_correlation(StageRegistry& r);
void register_shot_noise(StageRegistry& r);
void register_read_noise(StageRegistry& r);
void register_saturation(StageRegistry& r);
void register_demodulation(StageRegistry& r);
void register_fixed_pattern(StageRegistry& r);
void register_adc(StageRegistry& r);
void register_distance_noise(StageRegistry& r);
void register_subframe_average(StageRegistry& r);
void register_expression(StageRegistry& r);

}  // namespace tof
