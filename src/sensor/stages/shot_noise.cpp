// Photon shot noise and dark current (Lange 2000; PHYSICS.md): each tap becomes a Poisson count.
#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "noise_util.h"
#include "stages.h"

namespace tof {
namespace {

class ShotNoise final : public PixelStage {
 public:
  explicit ShotNoise(double dark_e_s) : dark_e_s_(dark_e_s) {}
  void run(const StageContext& ctx, Frame& frame) const override {
    if (!ctx.scene->sensor.noise) return;
    const size_t pixels = size_t(ctx.width) * ctx.height;
    // All taps of a pixel block in one pass: one task per block instead of one per tap.
    std::vector<float*> taps;
    std::vector<NoiseStream> streams;
    std::vector<double> dark_e;
    for_each_tap(ctx, frame, [&](float* t, size_t image, int tap) {
      taps.push_back(t);
      streams.emplace_back(ctx.seed, RandomStream::shot_noise, uint64_t(ctx.timing->index), image * 2 + tap);
      dark_e.push_back(dark_e_s_ * ctx.timing->exposures[image].duration_s);
    });
    tbb::parallel_for(tbb::blocked_range<size_t>(0, pixels, 1024), [&](const tbb::blocked_range<size_t>& r) {
      for (size_t k = 0; k < taps.size(); ++k)
        for (size_t p = r.begin(); p != r.end(); ++p)
          taps[k][p] = float(poisson(streams[k], p, double(taps[k][p]) + dark_e[k]));
    });
  }

 private:
  double dark_e_s_;
};

}  // namespace

void register_shot_noise(StageRegistry& r) {
  r.add(StageInfo{"shot_noise",
                  StageKind::pixel,
                  "Each tap of each phase image becomes Poisson(mean + dark current x exposure), from the "
                  "counter-based generator keyed by (seed, frame, phase image, tap, pixel). Off when sensor.noise = "
                  "false.",
                  {{"dark_current_e_s", "e-/s", 0.0, 0.0, 1e12, "dark current per tap"}},
                  {"tap_a_<i>", "tap_b_<i>"},
                  {"tap_a_<i>", "tap_b_<i>"},
                  "[[pipeline]]\nstage = \"shot_noise\"\ndark_current_e_s = 50.0"},
        StageRegistry::PixelFactory(
            [](const StageParams& p) { return std::make_unique<ShotNoise>(p.number("dark_current_e_s")); }));
}

}  // namespace tof
