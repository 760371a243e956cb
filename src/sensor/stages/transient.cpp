// The transient response (channel `transient`): the first exposure's signal electrons of
// every light path, binned by the path's optical length instead of correlated. Correlating
// the histogram afterwards gives that exposure's taps up to the bins' width (docs/physics.md),
// so one render serves any modulation (FLAT, Guo et al. 2018).
#include <cmath>

#include "stages.h"

namespace tof {
namespace {

class Transient final : public SampleStage {
 public:
  void run(const StageContext& ctx, int exposure, const SampleBuffer& b, SampleValues& values, TapSums& taps,
           float time_weight) const override {
    if (exposure != 0 || !ctx.transient || taps.transient.empty()) return;
    const TransientDesc& t = *ctx.transient;
    const double per_bin = 1.0 / t.bin_m;
    const size_t bins = size_t(t.bins);
    float* histogram = taps.transient.data();
    // Sampled paths' electrons apart where the frame keeps them apart (the indirect filter's).
    float* sampled_histogram = taps.sampled_transient.empty() ? nullptr : taps.sampled_transient.data();
    const bool returns = b.has_returns() && values.return_signal_e.size() == b.returns.size();
    auto add = [&](float* into, int32_t pixel, double path_m, float electrons) {
      if (electrons == 0.0f) return;
      const double at = std::floor((path_m - t.start_m) * per_bin);
      if (at < 0 || at >= double(bins)) return;  // outside the histogram's range
      into[size_t(pixel) * bins + size_t(at)] += electrons;
    };
    for (int i = 0; i < b.count; ++i) {
      if (!b.hit[i]) continue;
      const float w = b.weight[i] * time_weight;
      for (int l = 0; l < b.lights; ++l) {
        const size_t slot = size_t(i) * b.lights + l;
        add(histogram, b.pixel[i], double(b.light_distance_m[slot]) + double(b.distance_m[i]),
            w * values.light_signal_e[slot]);
      }
      if (returns)
        for (uint32_t r = b.return_begin[size_t(i)]; r < b.return_begin[size_t(i) + 1]; ++r) {
          // The smooth share apart, as the correlation keeps it apart from the taps (add skips zeros).
          const float electrons = w * values.return_signal_e[r];
          const float apart = sampled_histogram ? b.returns[r].smooth_part(electrons) : 0.0f;
          add(histogram, b.pixel[i], b.returns[r].path_m, electrons - apart);
          if (sampled_histogram) add(sampled_histogram, b.pixel[i], b.returns[r].path_m, apart);
        }
    }
  }
};

}  // namespace

void register_transient(StageRegistry& r) {
  r.add(
      StageInfo{
          .name = "transient",
          .kind = StageKind::sample,
          .summary =
              "The first exposure's signal electrons (no ambient light, before any noise) of every light path, "
              "binned by optical path length into channel `transient` (H, W, bins); the scene's [transient] table "
              "sets bins, bin_m and start_m and adds this stage after the other sample stages.",
          .parameters = {},
          .reads = {"hit", "weight", "light_signal_e", "distance_m", "light_distance_m"},
          .writes = {"transient"},
          .example = ""},
      StageRegistry::SampleFactory([](const StageParams&) { return std::make_unique<Transient>(); }));
}

}  // namespace tof
