// Photon shot noise and dark current (Lange 2000; PHYSICS.md): each tap becomes a Poisson count.
#include <fmt/format.h>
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
    for_each_tap(ctx, frame, [&](float* t, size_t image, int tap) {
      const double dark_e = dark_e_s_ * ctx.timing->exposures[image].duration_s;
      const NoiseStream stream(ctx.seed, RandomStream::shot_noise, uint64_t(ctx.timing->index), image * 2 + tap);
      tbb::parallel_for(size_t(0), pixels, [&](size_t p) { t[p] = float(poisson(stream, p, double(t[p]) + dark_e)); });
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
