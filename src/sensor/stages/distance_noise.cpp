// The related work's cheap model (Kuhnert and Stommel; Streckel et al.): Gaussian distance
// noise sigma(d) = k0 + k1 d + k2 d^2 on the ideal distance, no taps involved.
#include <fmt/format.h>

#include "noise_util.h"
#include "stages.h"

namespace tof {
namespace {

class DistanceNoise final : public PixelStage {
 public:
  DistanceNoise(double k0, double k1, double k2, bool noise) : k0_(k0), k1_(k1), k2_(k2), noise_(noise) {}
  void run(const StageContext& ctx, Frame& frame) const override {
    const int w = ctx.width, h = ctx.height;
    const float* truth = frame.at(channel::gt_distance);
    float* distance = frame.add(channel::distance, w, h);
    float* depth = frame.add(channel::depth, w, h);
    uint8_t* valid = frame.add(channel::valid, w, h);
    const NoiseStream stream(ctx.seed, RandomStream::distance_noise, uint64_t(ctx.timing->index), 0);
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) {
        const size_t p = size_t(v) * w + u;
        const double d = truth[p];
        if (!(d > 0)) {
          distance[p] = depth[p] = 0.0f;
          valid[p] = 0;
          continue;
        }
        const double sigma = k0_ + k1_ * d + k2_ * d * d;
        const double noisy = noise_ ? d + sigma * standard_normal(stream, p) : d;
        distance[p] = float(noisy);
        depth[p] = float(noisy * ctx.lens->chief_ray(u, v).z());
        valid[p] = 1;
      }
  }

 private:
  double k0_, k1_, k2_;
  bool noise_;  // sensor.noise
};

}  // namespace

void register_distance_noise(StageRegistry& r) {
  r.add(
      StageInfo{
          .name = "distance_noise",
          .kind = StageKind::pixel,
          .summary =
              "distance = gt_distance + Normal(0, (k0 + k1 d + k2 d^2)^2), depth from it; the cheap model of the "
              "related work. Use it alone: default_pipeline = false.",
          .parameters = {{"k0_m", "m", 0.005, 0.0, 10.0, "constant term"},
                         {"k1", "", 0.0, 0.0, 10.0, "linear term (m per m)"},
                         {"k2_per_m", "1/m", 0.0, 0.0, 10.0, "quadratic term"}},
          .reads = {channel::gt_distance.name},
          .writes = {channel::distance.name, channel::depth.name, channel::valid.name},
          .sensor_keys = {"noise"},
          .example =
              "default_pipeline = false\n[[pipeline]]\nstage = \"distance_noise\"\nk0_m = 0.002\nk2_per_m = 0.001"},
      StageRegistry::PixelFactory([](const StageParams& p) {
        return std::make_unique<DistanceNoise>(p.number("k0_m"), p.number("k1"), p.number("k2_per_m"),
                                               p.sensor_value("noise") != 0);
      }));
}

}  // namespace tof
