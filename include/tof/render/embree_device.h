#pragma once
// One Embree device for the process, with errors turned into exceptions.
#include <embree3/rtcore.h>

namespace tof {

RTCDevice embree_device();

// Flush-to-zero and denormals-are-zero, which Embree wants in every thread that traces.
void set_tracing_float_mode();

}  // namespace tof
