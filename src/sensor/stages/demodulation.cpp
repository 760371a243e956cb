// N-phase demodulation (Keller et al. 2007, eq. 3, general N; docs/physics.md).
#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include "tof/core/error.h"

#include "stages.h"

namespace tof {
namespace {

// The exposures of one modulation frequency, demodulated together.
struct FrequencyGroup {
  double frequency_hz = 0;
  double range_m = 0;  // c / (2 f)
  std::vector<size_t> images;
  std::vector<double> cos_tau, sin_tau;
};

// Groups in order of first appearance.
std::vector<FrequencyGroup> frequency_groups(const std::vector<Exposure>& exposures) {
  std::vector<FrequencyGroup> groups;
  for (size_t i = 0; i < exposures.size(); ++i) {
    const double f = exposures[i].modulation_frequency_hz;
    auto g = std::find_if(groups.begin(), groups.end(), [&](const FrequencyGroup& x) { return x.frequency_hz == f; });
    if (g == groups.end()) {
      groups.push_back({f, kSpeedOfLight_m_s / (2 * f), {}, {}, {}});
      g = groups.end() - 1;
    }
    g->images.push_back(i);
    g->cos_tau.push_back(std::cos(exposures[i].phase_offset_rad));
    g->sin_tau.push_back(std::sin(exposures[i].phase_offset_rad));
  }
  return groups;
}

class Demodulation final : public PixelStage {
 public:
  explicit Demodulation(double min_amplitude_e) : min_amplitude_e_(min_amplitude_e) {}
  void run(const StageContext& ctx, Frame& frame) const override {
    const int w = ctx.width, h = ctx.height;
    const auto& exposures = ctx.timing->exposures;
    const size_t n = exposures.size();
    const std::vector<FrequencyGroup> groups = frequency_groups(exposures);
    std::vector<double> frequencies;
    for (const auto& g : groups) frequencies.push_back(g.frequency_hz);
    const double range_m = groups.size() == 1 ? groups[0].range_m : unambiguous_range_m(frequencies);
    // Multi-frequency: candidates are the finest frequency's distance plus its wraps.
    const size_t finest = size_t(std::min_element(groups.begin(), groups.end(), [](auto& a, auto& b) {
                                   return a.range_m < b.range_m;
                                 }) - groups.begin());
    const int wraps = int(std::llround(range_m / groups[finest].range_m));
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
    tbb::parallel_for(0, h, [&](int v) {
      std::vector<double> group_distance(groups.size()), group_amplitude(groups.size());
      for (int u = 0; u < w; ++u) {
        const size_t p = size_t(v) * w + u;
        double sum = 0;
        for (size_t i = 0; i < n; ++i) {
          phase[i][p] = float(double(a[i][p]) - double(b[i][p]));
          sum += double(a[i][p]) + double(b[i][p]);
        }
        for (size_t g = 0; g < groups.size(); ++g) {
          const FrequencyGroup& group = groups[g];
          double re = 0, im = 0;
          for (size_t k = 0; k < group.images.size(); ++k) {
            const size_t i = group.images[k];
            const double d = double(a[i][p]) - double(b[i][p]);
            re += d * group.cos_tau[k];
            im -= d * group.sin_tau[k];
          }
          // float atan2 is exact to ~1e-7 rad, a tenth of a micrometre of distance.
          double phi = std::atan2(float(im), float(re));
          if (phi < 0) phi += 2 * M_PI;
          group_amplitude[g] = 2.0 / double(group.images.size()) * std::sqrt(re * re + im * im);
          group_distance[g] = phi / (2 * M_PI) * group.range_m;
        }
        double d = groups.size() == 1 ? group_distance[0] : unwrap(groups, finest, wraps, group_distance, group_amplitude);
        if (d >= range_m) d -= range_m;
        double amp = 0;
        bool bright = true;
        for (double x : group_amplitude) amp += x, bright &= x > min_amplitude_e_;
        amp /= double(groups.size());
        intensity[p] = float(sum / n);
        amplitude[p] = float(amp);
        const bool ok = bright && !(saturated && saturated[p]);
        valid[p] = ok ? 1 : 0;
        distance[p] = ok ? float(d) : 0.0f;
        depth[p] = ok ? float(d * ctx.lens->chief_ray(u, v).z()) : 0.0f;
      }
    });
  }

 private:
  // The distance in [0, combined range) that agrees best with every frequency's wrapped one:
  // each wrap of the finest frequency is a candidate, scored by the other frequencies'
  // residuals weighted by (amplitude / range)^2 (the inverse of their distance variance);
  // the winner is the weighted mean of all frequencies' distances unwrapped next to it.
  static double unwrap(const std::vector<FrequencyGroup>& groups, size_t finest, int wraps,
                       const std::vector<double>& distance, const std::vector<double>& amplitude) {
    auto weight = [&](size_t g) {
      const double x = amplitude[g] / groups[g].range_m;
      return x * x;
    };
    auto nearest = [&](size_t g, double near) {  // group g's distance unwrapped next to `near`
      return distance[g] + groups[g].range_m * std::round((near - distance[g]) / groups[g].range_m);
    };
    double best = distance[finest], best_cost = INFINITY;
    for (int k = 0; k < wraps; ++k) {
      const double candidate = distance[finest] + k * groups[finest].range_m;
      double cost = 0;
      for (size_t g = 0; g < groups.size(); ++g) {
        if (g == finest) continue;
        const double r = nearest(g, candidate) - candidate;
        cost += weight(g) * r * r;
      }
      if (cost < best_cost) best_cost = cost, best = candidate;
    }
    double sum = 0, total = 0;
    for (size_t g = 0; g < groups.size(); ++g) {
      sum += weight(g) * nearest(g, best);
      total += weight(g);
    }
    return total > 0 ? std::max(0.0, sum / total) : best;
  }

  double min_amplitude_e_;
};

}  // namespace

void register_demodulation(StageRegistry& r) {
  StageInfo info{"demodulation",
                  StageKind::pixel,
                  "phase_i = A_i - B_i; phi = atan2(-sum D_i sin tau_i, sum D_i cos tau_i) in [0, 2 pi); amplitude = "
                  "(2/N) |sum D_i exp(-j tau_i)|; intensity = mean(A_i + B_i); distance = c phi / (4 pi f), wrapped "
                  "into [0, c / (2 f)); depth = distance x the pixel ray's z; valid where not saturated and the "
                  "amplitude exceeds min_amplitude_e. Several modulation frequencies (each with 3 or more phase "
                  "images) are demodulated apart and unwrapped together into [0, c / (2 gcd(f))): the finest "
                  "frequency's wraps are scored by the others' residuals, weighted by (amplitude / range)^2; "
                  "amplitude is then the mean over the frequencies, and every one must exceed min_amplitude_e.",
                  {{"min_amplitude_e", "e-", 1e-3, 0.0, 1e12, "smallest amplitude of a valid pixel"}},
                  {"tap_a_<i>", "tap_b_<i>"},  // and `saturated` when a saturation stage ran
                  {"phase_<i>", "intensity", "amplitude", "distance", "depth", "valid"},
                  "[[pipeline]]\nstage = \"demodulation\"\nmin_amplitude_e = 20.0"};
  info.check = [](const SceneDesc& scene, const SourceLoc&) {
    if (scene.exposures.empty()) return;  // the sensor's `phases` images of one frequency
    std::map<double, int> per_frequency;
    for (const auto& e : scene.exposures) ++per_frequency[e.modulation_frequency_hz];
    std::vector<double> frequencies;
    double finest_range_m = INFINITY;
    for (const auto& [f, count] : per_frequency) {
      if (count < 3)
        throw InputError(scene.loc("exposure.0.start_s"),
                         fmt::format("the demodulation stage needs at least 3 phase images per modulation frequency; "
                                     "{:g} Hz has {}",
                                     f, count));
      if (std::fabs(f - std::round(f)) > 1e-6 * f)
        throw InputError(scene.loc("exposure.0.modulation_frequency_hz"),
                         fmt::format("multi-frequency unwrapping needs whole-hertz frequencies, got {:g} Hz", f));
      frequencies.push_back(f);
      finest_range_m = std::min(finest_range_m, kSpeedOfLight_m_s / (2 * f));
    }
    if (frequencies.size() > 1 && unambiguous_range_m(frequencies) / finest_range_m > 10000)
      throw InputError(scene.loc("exposure.0.modulation_frequency_hz"),
                       fmt::format("these modulation frequencies repeat together only every {:.4g} m ({:.0f} wraps of "
                                   "the finest); choose frequencies with a larger common divisor",
                                   unambiguous_range_m(frequencies), unambiguous_range_m(frequencies) / finest_range_m));
  };
  r.add(std::move(info), StageRegistry::PixelFactory(
            [](const StageParams& p) { return std::make_unique<Demodulation>(p.number("min_amplitude_e")); }));
}

}  // namespace tof
