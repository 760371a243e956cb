// Analogue-to-digital conversion: DN = round(gain N + offset), clipped to [0, 2^bits - 1].
#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "stages.h"

namespace tof {
namespace {

class Adc final : public PixelStage {
 public:
  Adc(double gain, double offset, double bits) : gain_(gain), offset_(offset), max_(std::ldexp(1.0, int(bits)) - 1) {}
  void run(const StageContext& ctx, Frame& frame) const override {
    const size_t pixels = size_t(ctx.width) * ctx.height;
    const bool quantise = ctx.scene->sensor.noise;  // an ideal sensor has no quantisation
    for_each_tap(ctx, frame, [&](float* t, size_t, int) {
      for (size_t p = 0; p < pixels; ++p) {
        double dn = gain_ * t[p] + offset_;
        if (quantise) dn = std::round(dn);
        t[p] = float(std::clamp(dn, 0.0, max_));
      }
    });
  }

 private:
  double gain_, offset_, max_;
};

}  // namespace

void register_adc(StageRegistry& r) {
  r.add(StageInfo{"adc",
                  StageKind::pixel,
                  "Converts each tap to digital numbers: DN = round(gain x electrons + offset), clipped to [0, 2^bits - "
                  "1] (no rounding when sensor.noise = false). Not in the default pipeline; with it, phase images, "
                  "intensity and amplitude are in DN (meta.json's phase_unit says so). Put it before demodulation: "
                  "default_pipeline = false and list the stages.",
                  {{"gain_dn_per_e", "DN/e-", 0.01, 1e-9, 1e9, "conversion gain"},
                   {"offset_dn", "DN", 0.0, -1e9, 1e9, "black level"},
                   {"bits", "bit", 12.0, 1.0, 32.0, "resolution"}},
                  {"tap_a_<i>", "tap_b_<i>"},
                  {"tap_a_<i>", "tap_b_<i>"},
                  "[[pipeline]]\nstage = \"adc\"\ngain_dn_per_e = 0.02\nbits = 12.0"},
        StageRegistry::PixelFactory([](const StageParams& p) {
          return std::make_unique<Adc>(p.number("gain_dn_per_e"), p.number("offset_dn"), p.number("bits"));
        }));
}

}  // namespace tof
