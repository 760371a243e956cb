// Analogue-to-digital conversion: DN = round(gain N + offset), clipped to [0, 2^bits - 1].
#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "stages.h"

namespace tof {
namespace {

class Adc final : public PointwiseStage {
 public:
  Adc(double gain, double offset, double bits, bool quantise)
      : gain_(gain), offset_(offset), max_(std::ldexp(1.0, int(bits)) - 1), quantise_(quantise) {}
  RowWork prepare(const StageContext& ctx, Frame& frame) const override {
    // A tap at either end of the converter's scale is clipped: its pixel is saturated.
    uint8_t* saturated = frame.find(channel::saturated);
    if (!saturated) saturated = frame.add(channel::saturated, ctx.width, ctx.height);
    std::vector<float*> taps;
    for_each_tap(ctx, frame, [&](float* t, size_t, int) { taps.push_back(t); });
    const size_t width = size_t(ctx.width);
    return [this, taps, saturated, width](int row_begin, int row_end) {
      for (float* t : taps)
        for (size_t p = size_t(row_begin) * width; p < size_t(row_end) * width; ++p) {
          double dn = gain_ * t[p] + offset_;
          if (quantise_) dn = std::round(dn);
          if (dn <= 0.0 || dn >= max_) saturated[p] = 1;
          t[p] = float(std::clamp(dn, 0.0, max_));
        }
    };
  }

 private:
  double gain_, offset_, max_;
  bool quantise_;  // sensor.noise: an ideal sensor has no quantisation
};

}  // namespace

void register_adc(StageRegistry& r) {
  StageInfo info{
      .name = "adc",
      .kind = StageKind::pixel,
      .summary =
          "Converts each tap to digital numbers: DN = round(gain x electrons + offset), clipped to [0, 2^bits - "
          "1] (no rounding when sensor.noise = false); a tap at 0 or 2^bits - 1 marks its pixel saturated (and "
          "invalid). Not in the default pipeline; with it, phase images, "
          "intensity and amplitude are in DN (meta.json's phase_unit says so). Put it before demodulation: "
          "default_pipeline = false and list the stages.",
      .parameters = {{"gain_dn_per_e", "DN/e-", 0.01, 1e-9, 1e9, "conversion gain"},
                     {"offset_dn", "DN", 0.0, -1e9, 1e9, "black level"},
                     {"bits", "bit", 12.0, 1.0, 32.0, "resolution"}},
      .reads = {channel::tap_a.pattern, channel::tap_b.pattern},
      .writes = {channel::tap_a.pattern, channel::tap_b.pattern, channel::saturated.name},
      .sensor_keys = {"noise"},
      .example = "[[pipeline]]\nstage = \"adc\"\ngain_dn_per_e = 0.02\nbits = 12.0"};
  info.tap_model = [](const StageParams& p, const SceneDesc&) {
    TapModel m;
    m.gain = p.number("gain_dn_per_e");
    m.offset = p.number("offset_dn");
    m.digitises = true;
    m.quantised = true;  // also without sensor.noise (no rounding then): validity follows the noise model
    return m;
  };
  r.add(std::move(info), StageRegistry::PixelFactory([](const StageParams& p) {
          return std::make_unique<Adc>(p.number("gain_dn_per_e"), p.number("offset_dn"), p.number("bits"),
                                       p.sensor_value("noise") != 0);
        }));
}

}  // namespace tof
