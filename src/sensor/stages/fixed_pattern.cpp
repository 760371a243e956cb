// Fixed-pattern noise (Schmidt and Jaehne 2009): per-pixel gain (PRNU) and offset (DSNU), fixed
// per sensor and seed: the same in every frame.
#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include "noise_util.h"
#include "stages.h"

namespace tof {
namespace {

class FixedPattern final : public PixelStage {
 public:
  FixedPattern(double prnu, double dsnu_e, bool noise) : prnu_(prnu), dsnu_e_(dsnu_e), noise_(noise) {}
  void run(const StageContext& ctx, Frame& frame) const override {
    if (!noise_ || (prnu_ == 0 && dsnu_e_ == 0)) return;
    const size_t pixels = size_t(ctx.width) * ctx.height;
    for_each_tap(ctx, frame, [&](float* t, size_t, int tap) {
      // Keyed without the frame or phase image: the pattern belongs to the chip.
      const NoiseStream stream(ctx.seed, RandomStream::fixed_pattern, 0, uint64_t(tap));
      tbb::parallel_for(size_t(0), pixels, [&](size_t p) {
        const double gain = 1 + prnu_ * standard_normal(stream, p, 0), offset = dsnu_e_ * standard_normal(stream, p, 2);
        t[p] = float(t[p] * gain + offset);
      });
    });
  }

 private:
  double prnu_, dsnu_e_;
  bool noise_;  // sensor.noise
};

}  // namespace

void register_fixed_pattern(StageRegistry& r) {
  r.add(
      StageInfo{
          .name = "fixed_pattern",
          .kind = StageKind::pixel,
          .summary =
              "Photo-response (PRNU: gain 1 + prnu z) and dark-signal (DSNU: offset dsnu_e z) non-uniformity per "
              "pixel and tap, z standard normal, fixed by the seed and the same in every frame. Not in the default "
              "pipeline: add it with default_pipeline = false where your chip model needs it (usually before "
              "shot_noise). Off when sensor.noise "
              "= false.",
          .parameters = {{"prnu", "", 0.0, 0.0, 1.0, "relative standard deviation of the per-pixel gain"},
                         {"dsnu_e", "e-", 0.0, 0.0, 1e9, "standard deviation of the per-pixel offset"}},
          .reads = {channel::tap_a.pattern, channel::tap_b.pattern},
          .writes = {channel::tap_a.pattern, channel::tap_b.pattern},
          .sensor_keys = {"noise"},
          .example = "[[pipeline]]\nstage = \"fixed_pattern\"\nprnu = 0.01\ndsnu_e = 5.0"},
      StageRegistry::PixelFactory([](const StageParams& p) {
        return std::make_unique<FixedPattern>(p.number("prnu"), p.number("dsnu_e"), p.sensor_value("noise") != 0);
      }));
}

}  // namespace tof
