// N-phase demodulation (Keller et al. 2007, eq. 3, general N; docs/physics.md).
#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <numeric>

#include <fmt/format.h>

#include "tof/core/error.h"
#include "tof/core/target_clones.h"
#include "fast_math.h"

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

// One phase image's part of a row's sums (tap difference D = A - B and sum A + B): the phase
// image D itself, sum += A + B, re += D cos tau, im -= D sin tau and the difference's noise
// variance. A loop the compiler vectorises; IEEE operations in the same order as one pixel at a
// time, so the same bits.
TOF_TARGET_CLONES void add_phase_image(int n, const float* __restrict a, const float* __restrict b, double cos_tau,
                                       double sin_tau, const TapChain noise, float* __restrict phase,
                                       double* __restrict sum, double* __restrict re, double* __restrict im,
                                       double* __restrict variance) {
  for (int u = 0; u < n; ++u) {
    const double d = double(a[u]) - double(b[u]), tap_sum = double(a[u]) + double(b[u]);
    phase[u] = float(d);
    sum[u] += tap_sum;
    re[u] += d * cos_tau;
    im[u] -= d * sin_tau;
    variance[u] += noise.difference_variance(tap_sum);
  }
}

// A row's outputs from its sums (tap sum, the two quadratures, the difference's variance), as
// loops the compiler vectorises: one in doubles and floats without branches (& instead of &&,
// both sides of every choice worked out), `ok` kept as a float, then the bytes. `ray_z` is the
// z of the row's chief rays, for the depth (a strided load of the rays themselves keeps the
// loop from vectorising); `images` the phase images; the thresholds in the taps' unit. `ok`
// is scratch for n values.
TOF_TARGET_CLONES void finish_one_frequency_row(int n, const double* __restrict sum, const double* __restrict re,
                                                const double* __restrict im, const double* __restrict variance,
                                                const uint8_t* __restrict saturated, const float* __restrict ray_z,
                                                double images, double group_range_m, double range_m,
                                                double min_amplitude, double min_snr, float* __restrict intensity,
                                                float* __restrict amplitude, float* __restrict distance,
                                                float* __restrict depth, float* __restrict distance_sigma,
                                                uint8_t* __restrict valid, float* __restrict ok) {
  for (int u = 0; u < n; ++u) {
    const double sigma = std::sqrt(2.0 * (variance[u] / images) / images);
    const double phi = angle_of(re[u], im[u]);
    const double amp = 2.0 / images * std::sqrt(re[u] * re[u] + im[u] * im[u]);
    double d = phi / (2 * M_PI) * group_range_m;
    d = d >= range_m ? d - range_m : d;
    const bool bright = (amp > min_amplitude) & (amp > min_snr * sigma);
    intensity[u] = float(sum[u] / images);
    amplitude[u] = float(amp);
    distance[u] = bright ? float(d) : 0.0f;
    depth[u] = bright ? float(d * double(ray_z[u])) : 0.0f;
    // The phase's noise is one quadrature's sigma over the amplitude (radians).
    const double sigma_m = group_range_m / (2 * M_PI) * sigma / amp;
    distance_sigma[u] = amp > 0 ? float(sigma_m) : INFINITY;
    ok[u] = bright ? 1.0f : 0.0f;
  }
  for (int u = 0; u < n; ++u) valid[u] = uint8_t(ok[u] != 0.0f) & uint8_t(saturated[u] == 0);
  for (int u = 0; u < n; ++u)
    if (saturated[u]) distance[u] = depth[u] = 0.0f;
}

// What one frame's demodulation needs, worked out once: the frequency groups, the taps it
// reads and the channels it writes.
struct DemodulationFrame {
  std::vector<FrequencyGroup> groups;
  double range_m = 0;  // the combined unambiguous range
  size_t finest = 0;   // the group with the shortest range
  int wraps = 1;       // the finest group's wraps in the combined range
  int width = 0;
  const Lens* lens = nullptr;
  TapChain chain;
  double min_amplitude = 0;  // in the taps' unit
  std::vector<const float*> a, b;
  std::vector<float*> phase;
  float *intensity = nullptr, *amplitude = nullptr, *distance = nullptr, *depth = nullptr, *distance_sigma = nullptr;
  uint8_t* valid = nullptr;
  const uint8_t* saturated = nullptr;  // null without a stage that marks saturation

  // The outputs of pixel p = (u, v) but its phase images: `ok` is the thresholds (and the
  // frequencies' agreement), the saturation mark is checked here.
  void finish_pixel(size_t p, int u, int v, double tap_sum_mean, double amp, double d, float sigma_m, bool ok) const {
    intensity[p] = float(tap_sum_mean);
    amplitude[p] = float(amp);
    ok = ok && !(saturated && saturated[p]);
    valid[p] = ok ? 1 : 0;
    distance[p] = ok ? float(d) : 0.0f;
    depth[p] = ok ? float(d * lens->chief_ray(u, v).z()) : 0.0f;
    distance_sigma[p] = sigma_m;
  }
};

class Demodulation final : public PointwiseStage {
 public:
  Demodulation(double min_amplitude_e, double min_snr, double max_unwrap_chi2, double min_unwrap_margin)
      : min_amplitude_e_(min_amplitude_e),
        min_snr_(min_snr),
        max_unwrap_chi2_(max_unwrap_chi2),
        min_unwrap_margin_(min_unwrap_margin) {}

  RowWork prepare(const StageContext& ctx, Frame& frame) const override {
    auto f = std::make_shared<DemodulationFrame>(plan(ctx, frame));
    if (f->groups.size() == 1)
      return [this, f](int row_begin, int row_end) { one_frequency_rows(*f, row_begin, row_end); };
    return [this, f](int row_begin, int row_end) {
      for (int v = row_begin; v < row_end; ++v) several_frequencies_row(*f, v);
    };
  }

 private:
  DemodulationFrame plan(const StageContext& ctx, Frame& frame) const {
    const int w = ctx.width, h = ctx.height;
    DemodulationFrame f;
    const auto& exposures = ctx.timing->exposures;
    const size_t n = exposures.size();
    f.groups = frequency_groups(exposures);
    std::vector<double> frequencies;
    for (const auto& g : f.groups) frequencies.push_back(g.frequency_hz);
    f.range_m = f.groups.size() == 1 ? f.groups[0].range_m : unambiguous_range_m(frequencies);
    // Multi-frequency: candidates are the finest frequency's distance plus its wraps.
    f.finest = size_t(
        std::min_element(f.groups.begin(), f.groups.end(), [](auto& a, auto& b) { return a.range_m < b.range_m; }) -
        f.groups.begin());
    f.wraps = int(std::llround(f.range_m / f.groups[f.finest].range_m));
    f.width = w;
    f.lens = ctx.lens;
    for (size_t i = 0; i < n; ++i) {
      f.a.push_back(frame.at(channel::tap_a, i));
      f.b.push_back(frame.at(channel::tap_b, i));
    }
    // Every row sets every pixel of these, so they start unfilled.
    for (size_t i = 0; i < n; ++i) f.phase.push_back(frame.add_to_fill(channel::phase, i, w, h));
    f.intensity = frame.add_to_fill(channel::intensity, w, h);
    f.amplitude = frame.add_to_fill(channel::amplitude, w, h);
    f.distance = frame.add_to_fill(channel::distance, w, h);
    f.depth = frame.add_to_fill(channel::depth, w, h);
    f.valid = frame.add_to_fill(channel::valid, w, h);
    f.distance_sigma = frame.add_to_fill(channel::distance_sigma, w, h);
    f.saturated = frame.find(channel::saturated);
    // The taps' unit and noise after the pixel stages before this one: the thresholds in the
    // taps' unit, and each phase image's noise variance from its tap sum.
    f.chain = ctx.tap_chain ? *ctx.tap_chain : TapChain{};
    f.min_amplitude = min_amplitude_e_ * f.chain.gain;
    return f;
  }

  // One frequency (the usual case): the sums of every pixel of a row, then its finishing, in
  // loops the compiler vectorises (the same operations in the same order as the general row
  // below).
  void one_frequency_rows(const DemodulationFrame& f, int row_begin, int row_end) const {
    const int w = f.width;
    const size_t n = f.a.size();
    const FrequencyGroup& group = f.groups[0];
    std::vector<double> sums(4 * size_t(w));
    std::vector<float> ok(static_cast<size_t>(w)), ray_z(static_cast<size_t>(w));
    const std::vector<uint8_t> none(f.saturated ? 0 : size_t(w), 0);
    for (int v = row_begin; v < row_end; ++v) {
      std::fill(sums.begin(), sums.end(), 0.0);
      double* sum = sums.data();
      double *re = sum + w, *im = re + w, *variance = im + w;
      const size_t row = size_t(v) * w;
      for (size_t i = 0; i < n; ++i)
        add_phase_image(w, f.a[i] + row, f.b[i] + row, group.cos_tau[i], group.sin_tau[i], f.chain, f.phase[i] + row,
                        sum, re, im, variance);
      for (int u = 0; u < w; ++u) ray_z[size_t(u)] = f.lens->chief_ray(u, v).z();
      finish_one_frequency_row(w, sum, re, im, variance, f.saturated ? f.saturated + row : none.data(), ray_z.data(),
                               double(n), group.range_m, f.range_m, f.min_amplitude, min_snr_, f.intensity + row,
                               f.amplitude + row, f.distance + row, f.depth + row, f.distance_sigma + row,
                               f.valid + row, ok.data());
    }
  }

  // Several frequencies: each group demodulated apart, then unwrapped together.
  void several_frequencies_row(const DemodulationFrame& f, int v) const {
    const int w = f.width;
    const size_t n = f.a.size();
    const auto& groups = f.groups;
    std::vector<double> group_distance(groups.size()), group_amplitude(groups.size()), group_sigma(groups.size());
    for (int u = 0; u < w; ++u) {
      const size_t p = size_t(v) * w + u;
      double sum = 0;
      for (size_t i = 0; i < n; ++i) {
        f.phase[i][p] = float(double(f.a[i][p]) - double(f.b[i][p]));
        sum += double(f.a[i][p]) + double(f.b[i][p]);
      }
      for (size_t g = 0; g < groups.size(); ++g) {
        const FrequencyGroup& group = groups[g];
        double re = 0, im = 0, variance = 0;
        for (size_t k = 0; k < group.images.size(); ++k) {
          const size_t i = group.images[k];
          const double d = double(f.a[i][p]) - double(f.b[i][p]);
          re += d * group.cos_tau[k];
          im -= d * group.sin_tau[k];
          variance += f.chain.difference_variance(double(f.a[i][p]) + double(f.b[i][p]));
        }
        // Each quadrature of (2/N) sum D_i exp(-j tau_i) has variance (2/N)^2 (N/2) mean Var(D_i).
        const double images = double(group.images.size());
        group_sigma[g] = std::sqrt(2.0 * (variance / images) / images);
        const double phi = angle_of(re, im);
        group_amplitude[g] = 2.0 / double(group.images.size()) * std::sqrt(re * re + im * im);
        group_distance[g] = phi / (2 * M_PI) * group.range_m;
      }
      bool agree = true;
      double d = unwrap(groups, f.finest, f.wraps, group_distance, group_amplitude, group_sigma, max_unwrap_chi2_,
                        min_unwrap_margin_, agree);
      if (d >= f.range_m) d -= f.range_m;
      double amp = 0;
      bool bright = true;
      for (size_t g = 0; g < groups.size(); ++g) {
        amp += group_amplitude[g];
        // Clearly above the noise the configured stages add (min_snr sigma of one
        // quadrature: a pixel of pure noise passes with probability exp(-min_snr^2 / 2)).
        bright &= group_amplitude[g] > f.min_amplitude && group_amplitude[g] > min_snr_ * group_sigma[g];
      }
      amp /= double(groups.size());
      // The unwrapped distance is the inverse-variance weighted mean of the frequencies'
      // distances, so its variance is 1 / sum (2 pi A_g / (R_g sigma_g))^2.
      double information = 0;
      for (size_t g = 0; g < groups.size(); ++g) {
        const double sd =
            group_amplitude[g] > 0 ? groups[g].range_m / (2 * M_PI) * group_sigma[g] / group_amplitude[g] : INFINITY;
        information += sd > 0 ? 1.0 / (sd * sd) : INFINITY;
      }
      f.finish_pixel(p, u, v, sum / double(n), amp, d, float(1.0 / std::sqrt(information)), bright && agree);
    }
  }

  // The distance in [0, combined range) that agrees best with every frequency's wrapped one:
  // each wrap of the finest frequency is a candidate, scored by the other frequencies'
  // residuals weighted by the inverse of their distance variance, w = (2 pi A / (R sigma))^2
  // (sigma the amplitude noise of the frequency's quadratures; without noise the weights are
  // (A / R)^2, the same up to a common factor for equal noise); the winner is the weighted mean
  // of all frequencies' distances unwrapped next to it. `agree` is false when its residuals
  // are not those of noise: chi^2 = sum w r^2 above max_chi2 (Kinect v2's consistency check).
  static double unwrap(const std::vector<FrequencyGroup>& groups, size_t finest, int wraps,
                       const std::vector<double>& distance, const std::vector<double>& amplitude,
                       const std::vector<double>& sigma, double max_chi2, double min_margin, bool& agree) {
    const bool noisy = std::all_of(sigma.begin(), sigma.end(), [](double s) { return s > 0; });
    auto weight = [&](size_t g) {
      const double x = amplitude[g] / groups[g].range_m;
      return noisy ? (2 * M_PI * x / sigma[g]) * (2 * M_PI * x / sigma[g]) : x * x;
    };
    auto nearest = [&](size_t g, double near) {  // group g's distance unwrapped next to `near`
      return distance[g] + groups[g].range_m * std::round((near - distance[g]) / groups[g].range_m);
    };
    double best = distance[finest], best_cost = INFINITY, second_cost = INFINITY;
    for (int k = 0; k < wraps; ++k) {
      const double candidate = distance[finest] + k * groups[finest].range_m;
      double cost = 0;
      for (size_t g = 0; g < groups.size(); ++g) {
        if (g == finest) continue;
        const double r = nearest(g, candidate) - candidate;
        cost += weight(g) * r * r;
      }
      if (cost < best_cost)
        second_cost = best_cost, best_cost = cost, best = candidate;
      else if (cost < second_cost)
        second_cost = cost;
    }
    double sum = 0, total = 0;
    for (size_t g = 0; g < groups.size(); ++g) {
      sum += weight(g) * nearest(g, best);
      total += weight(g);
    }
    const double estimate = total > 0 ? sum / total : best;
    if (noisy) {
      double chi2 = 0;
      for (size_t g = 0; g < groups.size(); ++g) {
        const double r = nearest(g, estimate) - estimate;
        chi2 += weight(g) * r * r;
      }
      // Consistent, and not ambiguous: another wrap that explains the frequencies nearly as
      // well (within min_margin of chi^2) would be taken as often under a little more noise.
      agree = chi2 <= max_chi2 && second_cost - best_cost >= min_margin;
    }
    return total > 0 ? std::max(0.0, estimate) : best;
  }

  double min_amplitude_e_, min_snr_, max_unwrap_chi2_, min_unwrap_margin_;
};

}  // namespace

void register_demodulation(StageRegistry& r) {
  StageInfo info{
      .name = "demodulation",
      .kind = StageKind::pixel,
      .summary =
          "phase_i = A_i - B_i; phi = atan2(-sum D_i sin tau_i, sum D_i cos tau_i) in [0, 2 pi); amplitude = "
          "(2/N) |sum D_i exp(-j tau_i)|; intensity = mean(A_i + B_i); distance = c phi / (4 pi f), wrapped "
          "into [0, c / (2 f)); depth = distance x the pixel ray's z; valid where not saturated and the "
          "amplitude exceeds both min_amplitude_e and min_snr x sigma, sigma^2 = (2/N) mean Var(A_i - B_i) the "
          "noise of one quadrature from what the earlier stages declare (shot noise: the tap sum; read noise: "
          "2 sigma_r^2; an ADC's gain and 1/6 DN^2 of rounding), whether or not sensor.noise draws it; "
          "distance_sigma = c / (4 pi f) sigma / amplitude, the distance's standard deviation under that noise. "
          "Several modulation frequencies (each with 3 "
          "or more phase images) are demodulated apart and unwrapped together into [0, c / (2 gcd(f))): the "
          "finest frequency's wraps are scored by the others' residuals weighted by their inverse distance "
          "variance (2 pi A / (R sigma))^2; amplitude is then the mean over the frequencies, every one must "
          "pass the thresholds, and a pixel whose frequencies disagree (chi^2 above max_unwrap_chi2) or whose "
          "second-best wrap fits within min_unwrap_margin of chi^2 is not valid.",
      .parameters =
          {{"min_amplitude_e", "e-", 1e-3, 0.0, 1e12,
            "smallest amplitude of a valid pixel, in electrons (converted by a digitising stage's gain)"},
           {"min_snr", "", 5.0, 0.0, 1e6,
            "a valid pixel's amplitude exceeds this many standard deviations of the noise the stages add"},
           {"max_unwrap_chi2", "", 16.0, 0.0, 1e12,
            "several frequencies: the most chi^2 = sum w r^2 of their disagreement for a valid pixel"},
           {"min_unwrap_margin", "", 9.0, 0.0, 1e12,
            "several frequencies: how much worse (in chi^2) the second-best wrap must fit for a valid pixel"}},
      .reads = {channel::tap_a.pattern, channel::tap_b.pattern},
      .writes =  // and `saturated` when a saturation stage ran
      {channel::phase.pattern, channel::intensity.name, channel::amplitude.name, channel::distance.name,
       channel::depth.name, channel::valid.name, channel::distance_sigma.name},
      .example = "[[pipeline]]\nstage = \"demodulation\"\nmin_amplitude_e = 20.0"};
  info.check = [](const SceneDesc& scene, const SourceLoc&) {
    if (scene.schedule_source == ScheduleSource::phases) return;  // `phases` (>= 3) images of one frequency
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
      throw InputError(
          scene.loc("exposure.0.modulation_frequency_hz"),
          fmt::format("these modulation frequencies repeat together only every {:.4g} m ({:.0f} wraps of "
                      "the finest); choose frequencies with a larger common divisor",
                      unambiguous_range_m(frequencies), unambiguous_range_m(frequencies) / finest_range_m));
  };
  r.add(std::move(info), StageRegistry::PixelFactory([](const StageParams& p) {
          return std::make_unique<Demodulation>(p.number("min_amplitude_e"), p.number("min_snr"),
                                                p.number("max_unwrap_chi2"), p.number("min_unwrap_margin"));
        }));
}

}  // namespace tof
