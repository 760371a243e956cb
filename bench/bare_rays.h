#pragma once
// The bare Embree loops the benchmarks compare against: one lane of a 16-wide packet set up
// as an unbounded ray and nothing else.
#include <embree3/rtcore.h>

#include <limits>

namespace tof::bench {

// Lane k of a packet: a ray from (ox, oy, oz) along (dx, dy, dz), unbounded, at `time`.
inline void set_ray(RTCRayHit16& packet, int k, float ox, float oy, float oz, float dx, float dy, float dz,
                    float time = 0.0f) {
  packet.ray.org_x[k] = ox, packet.ray.org_y[k] = oy, packet.ray.org_z[k] = oz;
  packet.ray.dir_x[k] = dx, packet.ray.dir_y[k] = dy, packet.ray.dir_z[k] = dz;
  packet.ray.tnear[k] = 0.0f;
  packet.ray.tfar[k] = std::numeric_limits<float>::infinity();
  packet.ray.mask[k] = 0xFFFFFFFF;
  packet.ray.time[k] = time;
  packet.ray.flags[k] = 0;
  packet.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
}

}  // namespace tof::bench
