// The two-tap pixel's correlation (docs/physics.md): each sample's electrons split between taps A
// and B by the correlation function at the light path's phase plus the exposure's offset.
#include <algorithm>
#include <cmath>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "tof/core/target_clones.h"
#include "fast_math.h"
#include "stages.h"

namespace tof {
namespace {

// Square-wave light against square-wave gating correlates to a triangle of the same period:
// 1 at 0, -1 at pi. Its odd harmonics (1/n^2) fold onto the fundamental under N-phase
// sampling and give the wiggling error.
double triangle(double x) {
  double y = std::fmod(x, 2 * M_PI);
  if (y < 0) y += 2 * M_PI;
  return y <= M_PI ? 1 - 2 * y / M_PI : -3 + 2 * y / M_PI;
}

// Triangle-wave light (slow, symmetric edges) against square-wave gating correlates to a
// piecewise parabola: (32 / pi^3) sum over odd n of (-1)^((n-1)/2) cos(n x) / n^3, which is
// 1 - 4 x^2 / pi^2 on |x| <= pi/2 and odd about pi/2. Its harmonics fall as 1/n^3: a third of
// the square wave's wiggle, shaped differently.
double parabola(double x) {
  double y = std::fmod(x, 2 * M_PI);
  if (y < 0) y += 2 * M_PI;
  if (y > M_PI) y = 2 * M_PI - y;  // even
  if (y <= M_PI / 2) return 1 - 4 * y * y / (M_PI * M_PI);
  const double z = M_PI - y;  // odd about pi / 2
  return -(1 - 4 * z * z / (M_PI * M_PI));
}

// A correlation function given by its Fourier series, c(x) = sum_k a_k cos(k x) + b_k sin(k x)
// (k >= 1: the mean does not correlate), tabulated once at kTableSize phases and read with
// linear interpolation (error below 3e-7 of the peak for a cosine).
class CorrelationTable {
 public:
  static constexpr int kTableSize = 4096;
  // `a[k]`, `b[k]` for k = 1 .. a.size() - 1 (index 0 unused); scaled to peak 1 when asked.
  CorrelationTable(const std::vector<double>& a, const std::vector<double>& b, bool unit_peak)
      : values_(kTableSize + 1) {
    double peak = 0;
    for (int i = 0; i <= kTableSize; ++i) {
      const double x = 2 * M_PI * i / kTableSize;
      double c = 0;
      for (size_t k = 1; k < a.size(); ++k) c += a[k] * std::cos(double(k) * x) + b[k] * std::sin(double(k) * x);
      values_[size_t(i)] = c;
      peak = std::max(peak, std::abs(c));
    }
    if (unit_peak)
      for (double& v : values_) v /= peak;
  }
  double operator()(double x) const {
    double t = x / (2 * M_PI);
    t = (t - std::floor(t)) * kTableSize;
    const int i = std::min(int(t), kTableSize - 1);
    const double w = t - i;
    return values_[size_t(i)] * (1 - w) + values_[size_t(i) + 1] * w;
  }

 private:
  std::vector<double> values_;
};

// A measured correlation function (sensor.correlation_table, n values over one period from
// phase 0), interpolated periodically by its Fourier series (trigonometric interpolation: a
// band-limited function sampled above twice its highest harmonic comes back exactly), with
// zero mean and peak 1. Harmonics up to the lookup table's own resolution (kTableSize / 2)
// are kept: the table could not hold higher ones, and the set-up stays O(n) per harmonic
// (a 65,536-value table took 100 s as a full O(n^2) transform).
std::unique_ptr<CorrelationTable> measured_correlation(const std::vector<double>& samples) {
  const int n = int(samples.size());
  const int harmonics = std::min(n / 2, CorrelationTable::kTableSize / 2);
  const size_t count = samples.size(), terms = size_t(harmonics) + 1;
  std::vector<double> cosine(count), sine(count), a(terms), b(terms);
  for (int j = 0; j < n; ++j)
    cosine[size_t(j)] = std::cos(2 * M_PI * j / n), sine[size_t(j)] = std::sin(2 * M_PI * j / n);
  for (int k = 1; k <= harmonics; ++k) {
    size_t phase = 0;  // k j mod n, exact in integers
    for (int j = 0; j < n; ++j, phase = (phase + size_t(k)) % size_t(n)) {
      a[size_t(k)] += samples[size_t(j)] * cosine[phase] * 2 / n;
      b[size_t(k)] += samples[size_t(j)] * sine[phase] * 2 / n;
    }
  }
  if (n % 2 == 0 && harmonics == n / 2) a[size_t(n / 2)] /= 2, b[size_t(n / 2)] = 0;  // the Nyquist term counts once
  return std::make_unique<CorrelationTable>(a, b, true);
}

// sensor.correlation_harmonics: c(x) = sum_n h_n cos(n x), scaled to peak 1.
std::unique_ptr<CorrelationTable> harmonic_correlation(const std::vector<double>& harmonics) {
  std::vector<double> a(harmonics.size() + 1), b(harmonics.size() + 1);
  for (size_t n = 0; n < harmonics.size(); ++n) a[n + 1] = harmonics[n];
  return std::make_unique<CorrelationTable>(a, b, true);
}

// Shaped square-wave light (sensor.light_duty_cycle, light_rise_time_s, light_fall_time_s)
// against the pixel's square gating (+1 for half the period, -1 for the other half): a
// trapezoid of mean 1, on for duty x period at half amplitude and centred on phase 0, with
// linear edges of the given durations. Its Fourier coefficients come from kSamples points per
// period; the correlation c(x) = (1 / T) int L(t - x) G(t) dt = sum_n (g_n / 2) (alpha_n cos(n x)
// - beta_n sin(n x)) over the gate's odd harmonics g_n = (4 / (n pi)) sin(n pi / 2), up to
// kHarmonics (the tail of an ideal square wave, 1 / n^2, leaves below 1e-3 of the peak).
// Not scaled: an ideal waveform (duty 0.5, no edges) is the triangle with peak 1, slower edges
// lower the peak, as they lower a real pixel's contrast at high frequencies.
std::unique_ptr<CorrelationTable> shaped_square_correlation(const SensorDesc& s, double frequency_hz) {
  constexpr int kSamples = 1 << 14, kHarmonics = 1023;
  const double rise = s.light_rise_time_s * frequency_hz, fall = s.light_fall_time_s * frequency_hz;  // in periods
  const double half_on = 0.5 * s.light_duty_cycle;
  std::vector<double> light(kSamples);
  double mean = 0;
  for (int j = 0; j < kSamples; ++j) {
    double t = double(j) / kSamples;  // in periods, [-1/2, 1/2)
    if (t >= 0.5) t -= 1.0;
    // Rising edge centred on -half_on, falling edge centred on +half_on.
    const double up = rise > 0 ? std::clamp((t + half_on) / rise + 0.5, 0.0, 1.0) : (t >= -half_on ? 1.0 : 0.0);
    const double down = fall > 0 ? std::clamp((half_on - t) / fall + 0.5, 0.0, 1.0) : (t < half_on ? 1.0 : 0.0);
    light[size_t(j)] = std::min(up, down);
    mean += light[size_t(j)] / kSamples;
  }
  std::vector<double> cosine(kSamples);
  for (int j = 0; j < kSamples; ++j) cosine[size_t(j)] = std::cos(2 * M_PI * j / kSamples);
  std::vector<double> a(kHarmonics + 1), b(kHarmonics + 1);
  for (int n = 1; n <= kHarmonics; n += 2) {
    double alpha = 0, beta = 0;
    for (int j = 0; j < kSamples; ++j) {
      const size_t phase = size_t((int64_t(n) * j) % kSamples);
      alpha += light[size_t(j)] * cosine[phase];
      beta += light[size_t(j)] * cosine[(phase + kSamples - kSamples / 4) % kSamples];  // sin = cos(x - pi/2)
    }
    alpha *= 2.0 / (kSamples * mean);
    beta *= 2.0 / (kSamples * mean);
    const double gate = 4 / (n * M_PI) * std::sin(n * M_PI / 2);
    a[size_t(n)] = gate / 2 * alpha;
    b[size_t(n)] = -gate / 2 * beta;
  }
  return std::make_unique<CorrelationTable>(a, b, false);
}

bool shaped_light(const SensorDesc& s) {
  return s.light_duty_cycle != 0.5 || s.light_rise_time_s > 0 || s.light_fall_time_s > 0;
}

// sensor.correlation, resolved once per call instead of compared per sample.
// The tabulated ones (measured, harmonics, shaped square-wave light) are all `table`.
enum class Model { sinusoidal, square, triangle, table };

Model model_named(const SensorDesc& s) {
  if (s.correlation == CorrelationFunction::square) return shaped_light(s) ? Model::table : Model::square;
  if (s.correlation == CorrelationFunction::triangle) return Model::triangle;
  if (s.correlation == CorrelationFunction::table || s.correlation == CorrelationFunction::harmonics)
    return Model::table;
  return Model::sinusoidal;
}

// C_d is the gate's contrast against sine light (2/pi for an ideal square gate, the default).
// The light's waveform adds its own contrast on top: through an ideal square gate
// (A - B) / (A + B) has the fundamental 2/pi for sine light, 8/pi^2 for square light and 16/pi^3
// for triangle light (docs/physics.md). The shape functions above have the fundamentals 1,
// 8/pi^2 and 32/pi^3 (the shaped square-wave table is the ideal gate's correlation itself), so
// these factors give every waveform its share of the same C_d. A measured table or harmonic list
// is scaled to peak 1, like the cosine: C_d is its peak contrast.
double waveform_gain(const SensorDesc& s, Model model) {
  switch (model) {
    case Model::square:
      return M_PI / 2;  // (8/pi^2) / (2/pi) / (8/pi^2)
    case Model::triangle:
      return M_PI / 4;  // (16/pi^3) / (2/pi) / (32/pi^3)
    case Model::table:
      return s.correlation == CorrelationFunction::square ? M_PI / 2 : 1.0;  // shaped square-wave light
    case Model::sinusoidal:
      break;
  }
  return 1.0;
}

// The correlation function c of the sensor's model at phase x (not the sinusoidal fast path).
double correlation_of(Model model, double x, const CorrelationTable* table) {
  switch (model) {
    case Model::square:
      return triangle(x);
    case Model::triangle:
      return parabola(x);
    case Model::table:
      return (*table)(x);
    case Model::sinusoidal:
      break;
  }
  return std::cos(x);
}

// cos(2 pi (f / c) (|L - P| + |P - C|) + tau) for all samples of a tile at once, as a loop
// the compiler vectorises. The path in cycles stays below a few cycles, where float resolves
// 1e-6 m; it is reduced to [-1/2, 1/2] and the cosine is its Taylor series to degree 16
// (within 5e-7 over the range).
TOF_TARGET_CLONES void cos_of_paths(const float* __restrict light_distance, const float* __restrict distance,
                                    float cycles_per_metre, float offset_cycles, float* __restrict out, int n) {
  for (int i = 0; i < n; ++i) {
    const float cycles = cycles_per_metre * (light_distance[i] + distance[i]) + offset_cycles;
    out[i] = cos_two_pi(cycles - std::nearbyint(cycles));
  }
}

// The same with each sample's pixel delay added to its path (pixel_delay).
TOF_TARGET_CLONES void cos_of_delayed_paths(const float* __restrict light_distance, const float* __restrict distance,
                                            const float* __restrict delay, float cycles_per_metre, float offset_cycles,
                                            float* __restrict out, int n) {
  for (int i = 0; i < n; ++i) {
    const float cycles = cycles_per_metre * (light_distance[i] + distance[i] + delay[i]) + offset_cycles;
    out[i] = cos_two_pi(cycles - std::nearbyint(cycles));
  }
}

// The same for the returns of a tile (light paths beyond the direct one): cos(2 pi (f / c) l + tau).
TOF_TARGET_CLONES void cos_of_returns(const PathReturn* __restrict returns, float cycles_per_metre, float offset_cycles,
                                      float* __restrict out, int n) {
  for (int i = 0; i < n; ++i) {
    const float cycles = cycles_per_metre * returns[i].path_m + offset_cycles;
    out[i] = cos_two_pi(cycles - std::nearbyint(cycles));
  }
}

// Each sample's share of taps A and B, weighted (zero for a miss), for a tile at once.
TOF_TARGET_CLONES void tap_shares(int n, const uint8_t* __restrict hit, const float* __restrict weight,
                                  const float* __restrict ambient, const float* __restrict signal,
                                  const float* __restrict cosine, float time_weight, float contrast,
                                  float* __restrict share_a, float* __restrict share_b) {
  for (int i = 0; i < n; ++i) {
    const float w = weight[i] * time_weight;
    const float sum = ambient[i] + signal[i], difference = contrast * signal[i] * cosine[i];
    const bool h = hit[i] != 0;
    share_a[i] = h ? w * 0.5f * (sum + difference) : 0.0f;
    share_b[i] = h ? w * 0.5f * (sum - difference) : 0.0f;
  }
}

// Whether the 16 samples from `pixel` are 16 consecutive pixels, one sample each.
bool one_per_pixel(const int32_t* __restrict pixel) {
  bool consecutive = true;
  for (int k = 1; k < 16; ++k) consecutive &= pixel[k] == pixel[0] + k;
  return consecutive;
}

// Adds the shares into the taps. A pixel's samples are consecutive in a tile: sum them in
// registers first, instead of a chain of loads and stores to the same two addresses. Where
// 16 samples are 16 consecutive pixels (a tile's row with one sample per pixel), their shares
// are added as a vector (the same sums: 0 + x is x).
TOF_TARGET_CLONES void accumulate(int n, const int32_t* __restrict pixel, const float* __restrict share_a,
                                  const float* __restrict share_b, float* __restrict a, float* __restrict b) {
  for (int i = 0; i < n;) {
    if (i + 16 <= n && one_per_pixel(pixel + i)) {
      float* __restrict row_a = a + pixel[i];
      float* __restrict row_b = b + pixel[i];
      for (int k = 0; k < 16; ++k) row_a[k] += share_a[i + k], row_b[k] += share_b[i + k];
      i += 16;
      continue;
    }
    const int32_t p = pixel[i];
    float sum_a = 0.0f, sum_b = 0.0f;
    for (; i < n && pixel[i] == p; ++i) sum_a += share_a[i], sum_b += share_b[i];
    a[p] += sum_a;
    b[p] += sum_b;
  }
}

class Correlation final : public SampleStage {
 public:
  // The sensor's correlation model, its tables and the pixel's contrast (the declared keys).
  // The model and its waveform gain are worked out here once, not per tile from the names.
  explicit Correlation(const SensorDesc& sensor)
      : sensor_(sensor),
        model_(model_named(sensor)),
        waveform_gain_(waveform_gain(sensor, model_)),
        tables_per_frequency_(sensor.correlation == CorrelationFunction::square &&
                              (sensor.light_rise_time_s > 0 || sensor.light_fall_time_s > 0)) {}
  void run(const StageContext& ctx, int exposure, const SampleBuffer& b, SampleValues& values, TapSums& taps,
           float time_weight) const override {
    const SensorDesc& s = sensor_;
    const Exposure& e = ctx.timing->exposures[size_t(exposure)];
    const Model model = model_;
    const bool sinusoidal = model == Model::sinusoidal;
    const CorrelationTable* measured = model == Model::table ? table(s, e.modulation_frequency_hz) : nullptr;
    const double k = 2 * M_PI * e.modulation_frequency_hz / kSpeedOfLight_m_s;  // phase per metre of path
    // The pixel's contrast, rolling off above its cut-off like a first-order low pass
    // (charge transfer too slow to follow the modulation).
    const double f_ratio = s.demodulation_cutoff_hz > 0 ? e.modulation_frequency_hz / s.demodulation_cutoff_hz : 0.0;
    const double contrast = s.demodulation_contrast * waveform_gain_ / std::sqrt(1 + f_ratio * f_ratio);
    float* a = taps.a[size_t(exposure)].data();
    float* bb = taps.b[size_t(exposure)].data();
    const float* signal = values.light_signal_e.data();
    const float* ambient = values.ambient_e.data();
    // A pixel_delay stage's delays (of this tile: it runs before correlation).
    const bool delayed = values.path_delay_m.size() == size_t(b.count);
    const float half_contrast = float(0.5 * contrast);
    if (sinusoidal && b.lights == 1) {
      // One illuminator (the usual case): the cosines of the whole tile in one vector pass.
      const size_t n = size_t(b.count);
      values.scratch.resize(3 * n);
      float* c = values.scratch.data();
      const double offset = e.phase_offset_rad / (2 * M_PI);
      if (delayed)
        cos_of_delayed_paths(b.light_distance_m.data(), b.distance_m.data(), values.path_delay_m.data(),
                             float(e.modulation_frequency_hz / kSpeedOfLight_m_s), float(offset - std::floor(offset)),
                             c, b.count);
      else
        cos_of_paths(b.light_distance_m.data(), b.distance_m.data(),
                     float(e.modulation_frequency_hz / kSpeedOfLight_m_s), float(offset - std::floor(offset)), c,
                     b.count);
      tap_shares(b.count, b.hit.data(), b.weight.data(), ambient, signal, c, time_weight, 2.0f * half_contrast, c + n,
                 c + 2 * n);
      accumulate(b.count, b.pixel.data(), c + n, c + 2 * n, a, bb);
      if (b.has_returns() && values.return_signal_e.size() == b.returns.size())
        add_returns(b, values, e, contrast, model, measured, time_weight, a, bb, sampled_taps(taps, exposure));
      return;
    }
    for (int i = 0; i < b.count; ++i) {
      if (!b.hit[i]) continue;
      const float w = b.weight[i] * time_weight;
      float sum = ambient[i], difference = 0.0f;  // A + B and A - B of this sample
      for (int l = 0; l < b.lights; ++l) {
        const size_t slot = size_t(i) * b.lights + l;
        if (signal[slot] == 0.0f) continue;
        // Path from the light to the surface and on to the optical centre; the phase in
        // double, its cosine in float (float's range reduction is exact for the few tens of
        // radians a scene spans, and 1e-7 of a cycle is a micrometre).
        const double delay = delayed ? double(values.path_delay_m[size_t(i)]) : 0.0;
        const double phase =
            k * (double(b.light_distance_m[slot]) + double(b.distance_m[i]) + delay) + e.phase_offset_rad;
        const float c = sinusoidal ? std::cos(float(phase)) : float(correlation_of(model, phase, measured));
        sum += signal[slot];
        difference += 2.0f * half_contrast * signal[slot] * c;
      }
      a[b.pixel[i]] += w * 0.5f * (sum + difference);
      bb[b.pixel[i]] += w * 0.5f * (sum - difference);
    }
    if (b.has_returns() && values.return_signal_e.size() == b.returns.size())
      add_returns(b, values, e, contrast, model, measured, time_weight, a, bb, sampled_taps(taps, exposure));
  }

 private:
  // The tabulated correlation for the scene's sensor at one frequency (the same table for every
  // frequency unless the light's edges make it depend on it), built once: stages live as long
  // as their pipeline, which serves one scene.
  const CorrelationTable* table(const SensorDesc& s, double frequency_hz) const {
    const double key = tables_per_frequency_ ? frequency_hz : 0.0;
    std::lock_guard<std::mutex> lock(tables_mutex_);
    for (const auto& [f, t] : tables_)
      if (f == key) return t.get();
    std::unique_ptr<CorrelationTable> t =
        s.correlation == CorrelationFunction::table       ? measured_correlation(s.correlation_table)
        : s.correlation == CorrelationFunction::harmonics ? harmonic_correlation(s.correlation_harmonics)
                                                          : shaped_square_correlation(s, frequency_hz);
    tables_.emplace_back(key, std::move(t));
    return tables_.back().second.get();
  }
  SensorDesc sensor_;
  Model model_;
  double waveform_gain_;
  bool tables_per_frequency_;  // shaped square-wave light: its table depends on the frequency
  mutable std::mutex tables_mutex_;
  mutable std::vector<std::pair<double, std::unique_ptr<CorrelationTable>>> tables_;

  // The taps that sampled paths' returns go to: apart (sampled_tap_*) where the frame keeps
  // them apart, else the taps themselves (both null).
  struct SampledTaps {
    float* a = nullptr;
    float* b = nullptr;
  };
  static SampledTaps sampled_taps(const TapSums& taps, int exposure) {
    if (size_t(exposure) >= taps.sampled_a.size()) return {};
    return {taps.sampled_a[size_t(exposure)].data(), taps.sampled_b[size_t(exposure)].data()};
  }

  // Every return correlated at its own path length, then summed (a phasor sum: the taps of a
  // pixel that sees several paths, never the taps of an averaged path). Sampled paths' returns
  // are summed apart and go to `sampled` where it is given.
  // (The cosines of a tile's returns in one vector pass, as for the direct light; `scratch` is
  // this call's own.)
  static void add_returns(const SampleBuffer& b, SampleValues& values, const Exposure& e, double contrast, Model model,
                          const CorrelationTable* table, float time_weight, float* a, float* bb, SampledTaps sampled) {
    const bool sinusoidal = model == Model::sinusoidal;
    const double k = 2 * M_PI * e.modulation_frequency_hz / kSpeedOfLight_m_s;
    std::vector<float>& cosine = values.scratch;
    const bool delayed = values.path_delay_m.size() == size_t(b.count);
    if (sinusoidal && !delayed) {
      cosine.resize(b.returns.size());
      const double offset = e.phase_offset_rad / (2 * M_PI);
      cos_of_returns(b.returns.data(), float(e.modulation_frequency_hz / kSpeedOfLight_m_s),
                     float(offset - std::floor(offset)), cosine.data(), int(b.returns.size()));
    }
    for (int i = 0; i < b.count; ++i) {
      const uint32_t first = b.return_begin[size_t(i)], last = b.return_begin[size_t(i) + 1];
      if (first == last) continue;
      // [0]: the light that goes to the taps, [1]: the smooth share of sampled paths kept apart.
      double sum[2] = {0, 0}, difference[2] = {0, 0};
      for (uint32_t r = first; r < last; ++r) {
        const double signal = values.return_signal_e[r];
        const double path_m = double(b.returns[r].path_m) + (delayed ? double(values.path_delay_m[size_t(i)]) : 0.0);
        const double c =
            sinusoidal && !delayed ? double(cosine[r]) : correlation_of(model, k * path_m + e.phase_offset_rad, table);
        const double apart = sampled.a ? b.returns[r].smooth_part(signal) : 0.0;
        sum[0] += signal - apart;
        difference[0] += contrast * (signal - apart) * c;
        sum[1] += apart;
        difference[1] += contrast * apart * c;
      }
      const double w = double(b.weight[i]) * time_weight;
      a[b.pixel[i]] += float(w * 0.5 * (sum[0] + difference[0]));
      bb[b.pixel[i]] += float(w * 0.5 * (sum[0] - difference[0]));
      if (sampled.a) {
        sampled.a[b.pixel[i]] += float(w * 0.5 * (sum[1] + difference[1]));
        sampled.b[b.pixel[i]] += float(w * 0.5 * (sum[1] - difference[1]));
      }
    }
  }
};

}  // namespace

void register_correlation(StageRegistry& r) {
  r.add(
      StageInfo{
          .name = "correlation",
          .kind = StageKind::sample,
          .summary =
              "Splits each sample's electrons between the pixel's taps: A = N/2 (1 + C_d c(phi + tau)) + N_amb/2, "
              "B = N/2 (1 - C_d c(phi + tau)) + N_amb/2, phi = 2 pi f (|L - P| + |P - C|) / c, summed over samples "
              "with their weights, and each further light path (return_signal_e, when an earlier stage wrote it) the "
              "same way at its own length. c is cos for sensor.correlation = \"sinusoidal\"; for \"square\" "
              "(square-wave light and "
              "gating) the triangle sum of odd n of (8/pi^2) cos(n x)/n^2; for \"triangle\" (triangle-wave light, "
              "square gating) the parabola (32/pi^3) sum of odd n of (-1)^((n-1)/2) cos(n x)/n^3; for \"table\" "
              "the measured sensor.correlation_table, Fourier-interpolated. C_d is the gate's contrast against sine "
              "light; square light has pi/2 and triangle light pi/4 of it at the correlation's peak (the fundamentals "
              "2/pi, 8/pi^2, 16/pi^3 of an ideal square gate), a table or harmonic list C_d at its peak.",
          .parameters = {},
          .reads = {"light_signal_e", "ambient_e", "distance_m", "light_distance_m", "weight"},
          .writes = {channel::tap_a.pattern, channel::tap_b.pattern},
          .sensor_keys = {"correlation", "correlation_table", "correlation_harmonics", "light_duty_cycle",
                          "light_rise_time_s", "light_fall_time_s", "demodulation_contrast", "demodulation_cutoff_hz"},
          .example = ""},
      StageRegistry::SampleFactory([](const StageParams& p) { return std::make_unique<Correlation>(*p.sensor_desc); }));
}

}  // namespace tof
