// Read noise: Gaussian, its table's read_noise_e (else sensor.read_noise_e) standard deviation per tap.
#include <fmt/format.h>

#include "tof/core/error.h"

#include "noise_util.h"
#include "stages.h"

namespace tof {
namespace {

// The stage's own read_noise_e, else the sensor's (its table's default, -1, says "the sensor's").
double read_noise_of(const StageParams& p) {
  const double own_e = p.number("read_noise_e");
  return own_e >= 0 ? own_e : p.sensor_value("read_noise_e");
}

class ReadNoise final : public PointwiseStage {
 public:
  ReadNoise(double sigma_e, bool noise) : sigma_e_(sigma_e), noise_(noise) {}
  RowWork prepare(const StageContext& ctx, Frame& frame) const override {
    if (!noise_ || sigma_e_ == 0) return {};
    std::vector<float*> taps;
    std::vector<NoiseStream> streams;
    for_each_tap(ctx, frame, [&](float* t, size_t image, int tap) {
      taps.push_back(t);
      streams.emplace_back(ctx.seed, RandomStream::read_noise, uint64_t(ctx.timing->index), image * 2 + tap);
    });
    const size_t width = size_t(ctx.width);
    return [taps, streams, width, sigma_e = sigma_e_](int row_begin, int row_end) {
      for (size_t k = 0; k < taps.size(); ++k)
        for (size_t p = size_t(row_begin) * width; p < size_t(row_end) * width; ++p)
          taps[k][p] += float(sigma_e * standard_normal(streams[k], p));
    };
  }

 private:
  double sigma_e_;
  bool noise_;  // sensor.noise
};

}  // namespace

void register_read_noise(StageRegistry& r) {
  StageInfo info{
      .name = "read_noise",
      .kind = StageKind::pixel,
      .summary =
          "Adds Normal(0, sigma^2) electrons to every tap, sigma = read_noise_e (else sensor.read_noise_e). Off "
          "when sensor.noise = false.",
      .parameters = {{"read_noise_e", "e-", -1.0, -1.0, 1e9,
                      "standard deviation per tap; -1 (the default): sensor.read_noise_e"}},
      .reads = {channel::tap_a.pattern, channel::tap_b.pattern},
      .writes = {channel::tap_a.pattern, channel::tap_b.pattern},
      .sensor_keys = {"noise", "read_noise_e"},
      .example = ""};
  info.tap_model = [](const StageParams& p, const SceneDesc&) {
    TapModel m;
    const double sigma = read_noise_of(p);
    m.variance_e2 = sigma * sigma;  // also without sensor.noise: validity follows the noise model
    return m;
  };
  r.add(std::move(info), StageRegistry::PixelFactory([](const StageParams& p) {
          const double sigma = p.number("read_noise_e");
          if (sigma < 0 && sigma != -1.0)
            throw InputError(p.loc_of("read_noise_e"), "read_noise_e must be >= 0 (or -1: sensor.read_noise_e)");
          return std::make_unique<ReadNoise>(read_noise_of(p), p.sensor_value("noise") != 0);
        }));
}

}  // namespace tof
