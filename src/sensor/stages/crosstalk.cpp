// Electrical and optical crosstalk between neighbouring pixels (charge diffusion, microlens
// spill): each pixel passes `share` of each tap's charge to each of its four neighbours and
// keeps the rest. Charge that would leave the image stays in its pixel, so each tap image's
// sum is unchanged. Applied per tap, before the photon and read noise.
#include <vector>

#include <tbb/parallel_for.h>

#include "stages.h"

namespace tof {
namespace {

class Crosstalk final : public PixelStage {
 public:
  explicit Crosstalk(double share) : share_(share) {}
  void run(const StageContext& ctx, Frame& frame) const override {
    if (share_ <= 0) return;
    const int w = ctx.width, h = ctx.height;
    for_each_tap(ctx, frame, [&](float* t, size_t, int) {
      const std::vector<float> in(t, t + size_t(w) * h);
      tbb::parallel_for(0, h, [&](int v) {
        for (int u = 0; u < w; ++u) {
          const size_t p = size_t(v) * w + u;
          double received = 0;
          int neighbours = 0;
          auto from = [&](int x, int y) {
            if (x < 0 || y < 0 || x >= w || y >= h) return;
            received += in[size_t(y) * w + x];
            ++neighbours;
          };
          from(u - 1, v), from(u + 1, v), from(u, v - 1), from(u, v + 1);
          // It gives `share` to each neighbour that exists and keeps the rest.
          t[p] = float(double(in[p]) * (1 - share_ * neighbours) + share_ * received);
        }
      });
    });
  }

 private:
  double share_;
};

}  // namespace

void register_crosstalk(StageRegistry& r) {
  StageInfo info{
      .name = "crosstalk",
      .kind = StageKind::pixel,
      .summary =
          "Each pixel passes `share` of every tap's charge to each of its four neighbours and keeps the rest "
          "(charge that would leave the image stays), conserving each tap image's sum. Runs before shot_noise.",
      .parameters = {{"share", "", 0.02, 0.0, 0.25, "fraction of a pixel's charge given to each neighbour"}},
      .reads = {channel::tap_a.pattern, channel::tap_b.pattern},
      .writes = {channel::tap_a.pattern, channel::tap_b.pattern},
      .example = "[[pipeline]]\nstage = \"crosstalk\"\nshare = 0.03"};
  info.runs_before = "shot_noise";
  r.add(std::move(info), StageRegistry::PixelFactory(
                             [](const StageParams& p) { return std::make_unique<Crosstalk>(p.number("share")); }));
}

}  // namespace tof
