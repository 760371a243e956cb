// N-phase demodulation (Keller et al. 2007, eq. 3, general N; PHYSICS.md).
#include <cmath>

#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include "tof/core/error.h"

#include "stages.h"

namespace tof {
namespace {

class Demodulation final : public PixelStage {
 public:
  explicit Demodulation(double min_amplitude_e) : min_amplitude_e_(min_amplitude_e) {}
  void run(const StageContext& ctx, Frame& frame) const override {
    const int w = ctx.width, h = ctx.height;
    const auto& exposures = ctx.timing->exposures;
    const size_t n = exposures.size();
    const double f = exposures.front().modulation_frequency_hz;
    const double range_m = kSpeedOfLight_m_s / (2 * f);
    std::vector<const float*> a(n), b(n);
    std::vector<float*> phase(n);
    for (size_t i = 0; i < n; ++i) {
      a[i] = frame.channels.at(tap_channel(i, 0)).data<float>();
      b[i] = frame.channels.at(tap_channel(i, 1)).data<float>();
    }
    for (size_t i = 0; i < n; ++i) phase[i] = frame.add(fmt::format("phase_{}", i), DType::f32, w, h).data<float>();
    float* intensity = frame.add("intensity", DType::f32, w, h).data<float>();
    float* amplitude = frame.add("amplitude", DType::f32, w, h).data<float>();
    float* distance = frame.add("distance", DType::f32, w, h).data<float>();
    float* depth = frame.add("depth", DType::f32, w, h).data<float>();
    uint8_t* valid = frame.add("valid", DType::u8, w, h).data<uint8_t>();
    const auto sat = frame.channels.find("saturated");
    const uint8_t* saturated = sat == frame.channels.end() ? nullptr : sat->second.data<uint8_t>();
    std::vector<double> cos_tau(n), sin_tau(n);
    for (size_t i = 0; i < n; ++i) {
      cos_tau[i] = std::cos(exposures[i].phase_offset_rad);
      sin_tau[i] = std::sin(exposures[i].phase_offset_rad);
    }
    tbb::parallel_for(0, h, [&](int v) {
      for (int u = 0; u < w; ++u) {
        const size_t p = size_t(v) * w + u;
        double re = 0, im = 0, sum = 0;
        for (size_t i = 0; i < n; ++i) {
          const double d = double(a[i][p]) - double(b[i][p]);
          phase[i][p] = float(d);
          re += d * cos_tau[i];
          im -= d * sin_tau[i];
          sum += double(a[i][p]) + double(b[i][p]);
        }
        // float atan2 is exact to ~1e-7 rad, a tenth of a micrometre of distance.
        double phi = std::atan2(float(im), float(re));
        if (phi < 0) phi += 2 * M_PI;
        const double amp = 2.0 / n * std::sqrt(re * re + im * im);
        intensity[p] = float(sum / n);
        amplitude[p] = float(amp);
        const bool ok = amp > min_amplitude_e_ && !(saturated && saturated[p]);
        valid[p] = ok ? 1 : 0;
        double d = phi / (2 * M_PI) * range_m;
        if (d >= range_m) d -= range_m;
        distance[p] = ok ? float(d) : 0.0f;
        depth[p] = ok ? float(d * ctx.lens->chief_ray(u, v).z()) : 0.0f;
      }
    });
  }

 private:
  double min_amplitude_e_;
};

}  // namespace

void register_demodulation(StageRegistry& r) {
  StageInfo info{"demodulation",
                  StageKind::pixel,
                  "phase_i = A_i - B_i; phi = atan2(-sum D_i sin tau_i, sum D_i cos tau_i) in [0, 2 pi); amplitude = "
                  "(2/N) |sum D_i exp(-j tau_i)|; intensity = mean(A_i + B_i); distance = c phi / (4 pi f), wrapped "
                  "into [0, c / (2 f)); depth = distance x the pixel ray's z; valid where not saturated and the "
                  "amplitude exceeds min_amplitude_e.",
                  {{"min_amplitude_e", "e-", 1e-3, 0.0, 1e12, "smallest amplitude of a valid pixel"}},
                  {"tap_a_<i>", "tap_b_<i>"},  // and `saturated` when a saturation stage ran
                  {"phase_<i>", "intensity", "amplitude", "distance", "depth", "valid"},
                  "[[pipeline]]\nstage = \"demodulation\"\nmin_amplitude_e = 20.0"};
  info.check = [](const SceneDesc& scene, const SourceLoc&) {
                    for (size_t i = 1; i < scene.exposures.size(); ++i)
                      if (scene.exposures[i].modulation_frequency_hz != scene.exposures[0].modulation_frequency_hz)
                        throw InputError(scene.loc(fmt::format("exposure.{}.modulation_frequency_hz", i)),
                                         "the demodulation stage needs one modulation frequency for all exposures; "
                                         "multi-frequency unwrapping is not implemented yet (set "
                                         "default_pipeline = false to gather such a schedule without it)");
                    if (scene.exposures.size() == 1 || scene.exposures.size() == 2)
                      throw InputError(scene.loc("exposure.0.start_s"),
                                       "the demodulation stage needs at least 3 phase images");
                  };
  r.add(std::move(info), StageRegistry::PixelFactory(
            [](const StageParams& p) { return std::make_unique<Demodulation>(p.number("min_amplitude_e")); }));
}

}  // namespace tof
