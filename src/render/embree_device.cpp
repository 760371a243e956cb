#include "tof/render/embree_device.h"

#include <pmmintrin.h>
#include <xmmintrin.h>

#include <mutex>

#include <spdlog/spdlog.h>

#include "tof/core/error.h"

namespace tof {

static void on_embree_error(void*, RTCError code, const char* message) {
  spdlog::error("embree error {}: {}", static_cast<int>(code), message ? message : "");
}

RTCDevice embree_device() {
  static RTCDevice device = [] {
    RTCDevice d = rtcNewDevice(nullptr);
    if (!d) throw RuntimeError("cannot create the Embree device");
    rtcSetDeviceErrorFunction(d, on_embree_error, nullptr);
    return d;
  }();
  return device;
}

void set_tracing_float_mode() {
  _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
  _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
}

}  // namespace tof
