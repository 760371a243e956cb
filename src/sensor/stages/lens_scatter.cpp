// Lens scattering (Mure-Dubois and Huegli 2007; docs/physics.md): a share of the light that
// reaches each pixel is spread over the image by a long-tailed point-spread function, so the
// phasors of bright near objects mix into dim far ones. Applied to every tap image (linear in
// the light), never to distances. The PSF is e^(-|dx| / scale) e^(-|dy| / scale), filtered
// recursively in O(1) per pixel whatever its scale (two first-order passes per axis). Each
// source pixel's PSF has unit mass over the whole plane, so what falls beyond the sensor's edge
// is lost and a halo is the same sum of its sources wherever else the image is bright (the
// stage is linear: scatter(x + y) = scatter(x) + scatter(y)).
#include <cmath>
#include <vector>

#include <tbb/parallel_for.h>

#include "stages.h"

namespace tof {
namespace {

// The symmetric exponential filter sum_k a^|k| x[i + k] along n values `stride` apart,
// normalised to unit mass over the infinite line ((1 - a) / (1 + a)): near the ends the part of
// the kernel beyond them is lost, not folded back.
void exponential_filter(double* x, int n, size_t stride, double a, std::vector<double>& forward) {
  forward.resize(size_t(n));
  double f = 0;
  for (int i = 0; i < n; ++i) forward[size_t(i)] = f = x[size_t(i) * stride] + a * f;
  double g = 0;
  const double norm = (1 - a) / (1 + a);
  for (int i = n - 1; i >= 0; --i) {
    const double xi = x[size_t(i) * stride];
    g = xi + a * g;
    x[size_t(i) * stride] = (forward[size_t(i)] + g - xi) * norm;
  }
}

class LensScatter final : public PixelStage {
 public:
  LensScatter(double share, double scale_px) : share_(share), scale_px_(scale_px) {}
  void run(const StageContext& ctx, Frame& frame) const override {
    if (share_ <= 0) return;
    const int w = ctx.width, h = ctx.height;
    const double a = std::exp(-1.0 / scale_px_);
    for_each_tap(ctx, frame, [&](float* t, size_t, int) {
      std::vector<double> spread(size_t(w) * h);
      for (size_t p = 0; p < spread.size(); ++p) spread[p] = share_ * double(t[p]);
      tbb::parallel_for(0, h, [&](int v) {
        thread_local std::vector<double> scratch;
        exponential_filter(&spread[size_t(v) * w], w, 1, a, scratch);
      });
      tbb::parallel_for(0, w, [&](int u) {
        thread_local std::vector<double> scratch;
        exponential_filter(&spread[size_t(u)], h, size_t(w), a, scratch);
      });
      for (size_t p = 0; p < spread.size(); ++p) t[p] = float((1 - share_) * double(t[p]) + spread[p]);
    });
  }

 private:
  double share_, scale_px_;
};

}  // namespace

void register_lens_scatter(StageRegistry& r) {
  StageInfo info{
      .name = "lens_scatter",
      .kind = StageKind::pixel,
      .summary =
          "Spreads `share` of each pixel's light over the image with the point-spread function "
          "e^(-|dx|/scale_px) e^(-|dy|/scale_px), normalised over the whole plane, so what falls beyond the "
          "sensor is lost (recursive filtering, O(1) per pixel): bright near objects' light reaches dim far "
          "pixels and pulls their distance towards them, and a halo never depends on bright regions elsewhere. "
          "Runs before shot_noise (scattering is optical).",
      .parameters = {{"share", "", 0.05, 0.0, 1.0, "fraction of each pixel's light that is scattered"},
                     {"scale_px", "px", 20.0, 0.01, 1e6, "decay length of the PSF's exponential tails"}},
      .reads = {channel::tap_a.pattern, channel::tap_b.pattern},
      .writes = {channel::tap_a.pattern, channel::tap_b.pattern},
      .example = "[[pipeline]]\nstage = \"lens_scatter\"\nshare = 0.1\nscale_px = 40.0"};
  info.runs_before = "shot_noise";
  r.add(std::move(info), StageRegistry::PixelFactory([](const StageParams& p) {
          return std::make_unique<LensScatter>(p.number("share"), p.number("scale_px"));
        }));
}

}  // namespace tof
