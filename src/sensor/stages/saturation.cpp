// Full-well saturation: a tap at or above sensor.full_well_e clips and the pixel is invalid.
#include <algorithm>

#include <fmt/format.h>

#include "tof/core/target_clones.h"
#include "stages.h"

namespace tof {
namespace {

// Clips n taps at `full` and marks those at or above it saturated, as a loop without branches
// that the compiler vectorises.
TOF_TARGET_CLONES void clip_taps(size_t n, float* __restrict tap, float full, uint8_t* __restrict saturated) {
  for (size_t p = 0; p < n; ++p) {
    saturated[p] |= uint8_t(tap[p] >= full);
    tap[p] = std::min(tap[p], full);
  }
}

class Saturation final : public PointwiseStage {
 public:
  explicit Saturation(double full_well_e) : full_well_e_(full_well_e) {}
  RowWork prepare(const StageContext& ctx, Frame& frame) const override {
    uint8_t* saturated = frame.add(channel::saturated, ctx.width, ctx.height);
    std::vector<float*> taps;
    for_each_tap(ctx, frame, [&](float* t, size_t, int) { taps.push_back(t); });
    const size_t width = size_t(ctx.width);
    return [taps, saturated, width, full = float(full_well_e_)](int row_begin, int row_end) {
      const size_t first = size_t(row_begin) * width, n = size_t(row_end - row_begin) * width;
      for (float* t : taps) clip_taps(n, t + first, full, saturated + first);
    };
  }

 private:
  double full_well_e_;  // sensor.full_well_e
};

}  // namespace

void register_saturation(StageRegistry& r) {
  r.add(StageInfo{.name = "saturation",
                  .kind = StageKind::pixel,
                  .summary =
                      "Clips every tap at sensor.full_well_e; a pixel with any tap at or above it is marked saturated "
                      "(and invalid).",
                  .parameters = {},
                  .reads = {channel::tap_a.pattern, channel::tap_b.pattern},
                  .writes = {channel::tap_a.pattern, channel::tap_b.pattern, channel::saturated.name},
                  .sensor_keys = {"full_well_e"},
                  .example = ""},
        StageRegistry::PixelFactory(
            [](const StageParams& p) { return std::make_unique<Saturation>(p.sensor_value("full_well_e")); }));
}

}  // namespace tof
