// Every built-in stage, registered in one place (OSPRay's registration.cpp pattern).
#include "stages.h"

namespace tof {

void register_builtin_stages(StageRegistry& r) {
  register_radiometry(r);
  register_correlation(r);
  register_shot_noise(r);
  register_read_noise(r);
  register_saturation(r);
  register_demodulation(r);
  register_fixed_pattern(r);
  register_adc(r);
  register_distance_noise(r);
  register_subframe_average(r);
  register_expression(r);
  register_transient(r);
  register_pixel_delay(r);
  register_lens_scatter(r);
  register_crosstalk(r);
  register_kinect_v2_decoding(r);
  register_indirect_filter(r);
}

}  // namespace tof
