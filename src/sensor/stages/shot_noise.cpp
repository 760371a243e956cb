// Photon shot noise and dark current (Lange 2000; docs/physics.md): each tap becomes a Poisson count.
#include <fmt/format.h>
#include <algorithm>
#include <cmath>

#include "tof/core/target_clones.h"
#include "fast_math.h"
#include "noise_util.h"
#include "stages.h"

namespace tof {
namespace {

// normal_variates (noise_util.h) compiled for each instruction set.
TOF_TARGET_CLONES void normals(uint64_t prefix, size_t first, int n, float* __restrict z) {
  normal_variates(prefix, first, n, z);
}

// The normal approximation of Poisson(mean) for every pixel of a block at once (variance
// mean + 1/12, the Poisson one to 0.3% above a mean of 30), rounded to whole electrons;
// `small` marks the pixels whose mean is below 30, which the exact method redoes.
TOF_TARGET_CLONES void large_mean_counts(int n, const float* __restrict tap, double dark_e, const float* __restrict z,
                                         float* __restrict count, uint8_t* __restrict small) {
  for (int i = 0; i < n; ++i) {
    const double mean = double(tap[i]) + dark_e;
    const double x = mean + std::sqrt(std::max(mean, 0.0)) * double(z[i]);
    count[i] = x > 0 ? float(std::floor(x + 0.5)) : 0.0f;
    small[i] = mean < 30 ? 1 : 0;
  }
}

class ShotNoise final : public PointwiseStage {
 public:
  ShotNoise(double dark_e_s, bool noise) : dark_e_s_(dark_e_s), noise_(noise) {}
  RowWork prepare(const StageContext& ctx, Frame& frame) const override {
    if (!noise_) return {};
    std::vector<float*> taps;
    std::vector<NoiseStream> streams;
    std::vector<double> dark_e;
    for_each_tap(ctx, frame, [&](float* t, size_t image, int tap) {
      taps.push_back(t);
      streams.emplace_back(ctx.seed, RandomStream::shot_noise, uint64_t(ctx.timing->index), image * 2 + tap);
      dark_e.push_back(dark_e_s_ * ctx.timing->exposures[image].duration_s);
    });
    const size_t width = size_t(ctx.width);
    // All taps of a pixel block in one pass, in pieces of kPiece pixels.
    return [taps, streams, dark_e, width](int row_begin, int row_end) {
      constexpr size_t kPiece = 1024;
      float z[kPiece], count[kPiece];
      uint8_t small[kPiece];
      const size_t end = size_t(row_end) * width;
      for (size_t first = size_t(row_begin) * width; first < end; first += kPiece) {
        const int n = int(std::min(kPiece, end - first));
        for (size_t k = 0; k < taps.size(); ++k) {
          normals(streams[k].prefix, first, n, z);
          float* t = taps[k] + first;
          large_mean_counts(n, t, dark_e[k], z, count, small);
          // The exact draws below a mean of 30 (from the tap before the large-mean counts
          // replace it), then the counts: a pass that vectorises where no mean is small.
          for (int i = 0; i < n; ++i)
            if (small[i]) count[i] = float(poisson(streams[k], first + size_t(i), double(t[i]) + dark_e[k]));
          std::copy(count, count + n, t);
        }
      }
    };
  }

 private:
  double dark_e_s_;
  bool noise_;  // sensor.noise
};

}  // namespace

void register_shot_noise(StageRegistry& r) {
  StageInfo info{.name = "shot_noise",
                 .kind = StageKind::pixel,
                 .summary =
                     "Each tap of each phase image becomes Poisson(mean + dark current x exposure), from the "
                     "counter-based generator keyed by (seed, frame, phase image, tap, pixel). Off when sensor.noise = "
                     "false.",
                 .parameters = {{"dark_current_e_s", "e-/s", 0.0, 0.0, 1e12, "dark current per tap"}},
                 .reads = {channel::tap_a.pattern, channel::tap_b.pattern},
                 .writes = {channel::tap_a.pattern, channel::tap_b.pattern},
                 .sensor_keys = {"noise"},
                 .example = "[[pipeline]]\nstage = \"shot_noise\"\ndark_current_e_s = 50.0"};
  // Poisson: the variance of a tap is its mean, which its value (with the dark electrons) estimates.
  // Declared whether or not sensor.noise draws it: validity follows the noise model, so that a
  // noise-free render marks not valid what the noise would make unusable.
  info.tap_model = [](const StageParams&, const SceneDesc&) {
    TapModel m;
    m.variance_per_electron = 1.0;
    return m;
  };
  r.add(std::move(info), StageRegistry::PixelFactory([](const StageParams& p) {
          return std::make_unique<ShotNoise>(p.number("dark_current_e_s"), p.sensor_value("noise") != 0);
        }));
}

}  // namespace tof
