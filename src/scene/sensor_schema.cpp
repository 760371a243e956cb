#include "sensor_schema.h"

#include <fmt/format.h>

#include "tof/scene/sensor_keys.h"

namespace tof {

const std::vector<SensorKey>& sensor_keys() {
  static const std::vector<SensorKey> keys = {
      {.key = "`preset`",
       .unit = "–",
       .default_text = "none",
       .range_text = "a name from `tofsim presets`",
       .meaning = "start from a real camera ([presets.md](presets.md)); every key the scene gives overrides the "
                  "preset's (see below)"},
      {.key = "`resolution`",
       .unit = "px",
       .default_text = "`[176, 144]`",
       .range_text = "each 1..16384",
       .meaning = "width, height"},
      {.key = "`fov_deg`",
       .unit = "degree",
       .default_text = "`60.0`",
       .range_text = "(0, 180)",
       .meaning = "horizontal field of view of the pinhole; fx = fy = W / (2 tan(fov/2))"},
      {.key = "`fx`, `fy`",
       .unit = "px",
       .default_text = "from `fov_deg`",
       .range_text = "> 0",
       .meaning = "focal lengths; both or neither; not with `fov_deg`"},
      {.key = "`cx`, `cy`",
       .unit = "px",
       .default_text = "`(W-1)/2`, `(H-1)/2`",
       .range_text = "any",
       .meaning = "principal point (pixel centres at integer coordinates)"},
      {.key = "`distortion`",
       .unit = "–",
       .default_text = "`[0, 0, 0, 0, 0]`",
       .range_text = "finite; must not fold over inside the image",
       .meaning = "OpenCV k1, k2, p1, p2, k3; inverted exactly per pixel"},
      {.key = "`modulation_frequency_hz`",
       .unit = "Hz",
       .default_text = "`20e6`",
       .range_text = "> 0",
       .meaning = "modulation frequency",
       .member = &SensorDesc::modulation_frequency_hz,
       .range = Range::positive(),
       .meta = SensorKey::Meta::always},
      {.key = "`modulation_frequencies_hz`",
       .unit = "Hz",
       .default_text = "none",
       .range_text = "1 to 16 distinct values > 0",
       .meaning = "several frequencies: `phases` images at each, in the order given, back to back (the same as writing "
                  "the `[[exposure]]` tables); not with `modulation_frequency_hz` or `[[exposure]]`"},
      {.key = "`phases`",
       .unit = "–",
       .default_text = "`4`",
       .range_text = "3..64",
       .meaning = "phase images per frame, offsets 2 pi i / phases",
       .member = &SensorDesc::phases,
       .integer_min = 3,
       .integer_max = 64,
       .meta = SensorKey::Meta::always},
      {.key = "`frame_rate_hz`",
       .unit = "Hz",
       .default_text = "`30.0`",
       .range_text = "> 0",
       .meaning = "frame k starts at `start_time_s + k / frame_rate_hz`",
       .member = &SensorDesc::frame_rate_hz,
       .range = Range::positive(),
       .meta = SensorKey::Meta::always},
      {.key = "`exposure_time_s`",
       .unit = "s",
       .default_text = "`1e-3`",
       .range_text = "> 0",
       .meaning = "integration time of one phase image",
       .member = &SensorDesc::exposure_time_s,
       .range = Range::positive(),
       .meta = SensorKey::Meta::always},
      {.key = "`readout_time_s`",
       .unit = "s",
       .default_text = "`0.0`",
       .range_text = ">= 0",
       .meaning = "dead time after each phase image",
       .member = &SensorDesc::readout_time_s,
       .range = Range::non_negative(),
       .meta = SensorKey::Meta::always},
      {.key = "`correlation`",
       .unit = "–",
       .default_text = "`\"sinusoidal\"`",
       .range_text = "`sinusoidal`, `square`, `triangle`, `table`, `harmonics`",
       .meaning = "correlation function of the pixel: `sinusoidal` cos; `square` square-wave light and gating, the "
                  "triangle (8/pi^2) sum cos(n x)/n^2 (wiggle +-8.5 cm at 20 MHz); `triangle` triangle-wave light and "
                  "square gating, the parabola (32/pi^3) sum (-1)^((n-1)/2) cos(n x)/n^3 (wiggle +-5.4 cm); `table` a "
                  "measured one, `correlation_table`; `harmonics` its Fourier coefficients, `correlation_harmonics`",
       .member = &SensorDesc::correlation,
       .words = {"sinusoidal", "square", "triangle", "table", "harmonics"},
       .meta = SensorKey::Meta::always},
      {.key = "`correlation_table`",
       .unit = "–",
       .default_text = "–",
       .range_text = "3 to 65536 finite numbers, not all equal",
       .meaning = "with `correlation = \"table\"`: the correlation function at n equidistant phases over one period, "
                  "from phase 0; interpolated by its Fourier series (a cosine sampled at 3 or more phases is exactly "
                  "the sinusoidal model), then shifted to zero mean and scaled to peak 1 (`demodulation_contrast` sets "
                  "the depth)"},
      {.key = "`correlation_harmonics`",
       .unit = "–",
       .default_text = "–",
       .range_text = "1 to 1024 finite numbers, not all 0",
       .meaning = "with `correlation = \"harmonics\"`: c(x) = sum_n h_n cos(n x), n = 1, 2, ..., scaled to peak 1"},
      {.key = "`light_duty_cycle`",
       .unit = "–",
       .default_text = "`0.5`",
       .range_text = "(0, 1)",
       .meaning = "with `correlation = \"square\"`: the fraction of the period the light is on (at half amplitude)",
       .member = &SensorDesc::light_duty_cycle,
       .range = Range{0.0, 1.0, true, true},
       .meta = SensorKey::Meta::when_not_default},
      {.key = "`light_rise_time_s`, `light_fall_time_s`",
       .unit = "s",
       .default_text = "`0.0`",
       .range_text = ">= 0; (rise + fall) / 2 <= min(duty, 1 - duty) / f at every frequency",
       .meaning = "with `correlation = \"square\"`: the light's linear edges (the correlation then depends on the "
                  "frequency; docs/physics.md)"},
      {.key = "`demodulation_cutoff_hz`",
       .unit = "Hz",
       .default_text = "`0` (off)",
       .range_text = ">= 0",
       .meaning = "the contrast falls as C_d / sqrt(1 + (f / f_c)^2) at each exposure's frequency",
       .member = &SensorDesc::demodulation_cutoff_hz,
       .range = Range::non_negative(),
       .meta = SensorKey::Meta::when_not_default},
      {.key = "`noise`",
       .unit = "–",
       .default_text = "`true`",
       .range_text = "bool",
       .meaning = "false: ideal sensor (no noise stage runs, no ADC rounding)",
       .member = &SensorDesc::noise,
       .meta = SensorKey::Meta::always},
      {.key = "`pixel_pitch_um`",
       .unit = "µm",
       .default_text = "`45.0`",
       .range_text = "> 0",
       .meaning = "pixel pitch",
       .member = &SensorDesc::pixel_pitch_um,
       .range = Range::positive(),
       .meta = SensorKey::Meta::always},
      {.key = "`fill_factor`",
       .unit = "–",
       .default_text = "`1.0`",
       .range_text = "(0, 1]",
       .meaning = "light-sensitive fraction of the pixel: spatial samples cover its central sqrt(ff) x sqrt(ff) square",
       .member = &SensorDesc::fill_factor,
       .range = Range{0.0, 1.0, true, false},
       .meta = SensorKey::Meta::always},
      {.key = "`quantum_efficiency`",
       .unit = "–",
       .default_text = "`0.8`",
       .range_text = "(0, 1]",
       .meaning = "electrons per photon",
       .member = &SensorDesc::quantum_efficiency,
       .range = Range{0.0, 1.0, true, false},
       .meta = SensorKey::Meta::always},
      {.key = "`wavelength_nm`",
       .unit = "nm",
       .default_text = "`850.0`",
       .range_text = "> 0",
       .meaning = "illumination wavelength",
       .member = &SensorDesc::wavelength_nm,
       .range = Range::positive(),
       .meta = SensorKey::Meta::always},
      {.key = "`demodulation_contrast`",
       .unit = "–",
       .default_text = "`2/pi` = 0.6366",
       .range_text = "(0, 1]",
       .meaning = "C_d of the two-tap pixel: (A - B) / (A + B) of an unshadowed signal at zero phase; 2/pi is the most "
                  "that sine-modulated light gated by a square two-tap pixel reaches (real pixels: 0.3 to 0.8)",
       .member = &SensorDesc::demodulation_contrast,
       .range = Range{0.0, 1.0, true, false},
       .meta = SensorKey::Meta::always},
      {.key = "`full_well_e`",
       .unit = "e⁻",
       .default_text = "`1e6`",
       .range_text = "> 0",
       .meaning = "a tap at or above this saturates",
       .member = &SensorDesc::full_well_e,
       .range = Range::positive(),
       .meta = SensorKey::Meta::always},
      {.key = "`read_noise_e`",
       .unit = "e⁻",
       .default_text = "`0.0`",
       .range_text = ">= 0",
       .meaning = "read noise standard deviation per tap",
       .member = &SensorDesc::read_noise_e,
       .range = Range::non_negative(),
       .meta = SensorKey::Meta::always},
      {.key = "`aperture_mm`",
       .unit = "mm",
       .default_text = "focal_length_mm / 1.4 (4.9 for the defaults)",
       .range_text = "> 0",
       .meaning = "lens aperture diameter (depth of field; the light it collects, (pi/4) D^2 / (fx fy) per pixel at "
                  "the centre)",
       .member = &SensorDesc::aperture_mm,
       .range = Range::positive(),
       .meta = SensorKey::Meta::always},
      {.key = "`focal_length_mm`",
       .unit = "mm",
       .default_text = "fx x pitch (6.86 for the defaults)",
       .range_text = "> 0",
       .meaning = "lens focal length; alone (without `fov_deg`, `fx`, `fy`) it defines fx = fy = focal_length / "
                  "pixel_pitch; with them it must agree within 1%",
       .member = &SensorDesc::focal_length_mm,
       .range = Range::positive(),
       .meta = SensorKey::Meta::always},
      {.key = "`depth_of_field`",
       .unit = "–",
       .default_text = "`false`",
       .range_text = "bool",
       .meaning = "thin-lens rays through the aperture; needs `sampling.spatial` or `sampling.lens` > 1",
       .member = &SensorDesc::depth_of_field,
       .meta = SensorKey::Meta::always},
      {.key = "`focus_distance_m`",
       .unit = "m",
       .default_text = "`2.0`",
       .range_text = "> 0",
       .meaning = "depth (z) of the plane in focus",
       .member = &SensorDesc::focus_distance_m,
       .range = Range::positive(),
       .meta = SensorKey::Meta::always},
      {.key = "`ambient_w_m2`",
       .unit = "W/m²",
       .default_text = "`0.0`",
       .range_text = ">= 0",
       .meaning = "unmodulated irradiance at every surface",
       .member = &SensorDesc::ambient_w_m2,
       .range = Range::non_negative(),
       .meta = SensorKey::Meta::always},
      {.key = "`bandpass_width_nm`",
       .unit = "nm",
       .default_text = "`0` (no filter)",
       .range_text = "> 0",
       .meaning = "the sensor's optical bandpass (rectangular, full width); it passes `bandpass_transmission` of the "
                  "signal and of the ambient light, and the illumination's wavelength must lie inside it",
       .member = &SensorDesc::bandpass_width_nm,
       .range = Range::positive(),
       .meta = SensorKey::Meta::by_hand},
      {.key = "`bandpass_centre_nm`",
       .unit = "nm",
       .default_text = "`wavelength_nm`",
       .range_text = "> 0",
       .meaning = "its centre",
       .member = &SensorDesc::bandpass_centre_nm,
       .range = Range::positive(),
       .meta = SensorKey::Meta::by_hand},
      {.key = "`bandpass_transmission`",
       .unit = "–",
       .default_text = "`1.0`",
       .range_text = "(0, 1)",
       .meaning = "its peak transmission",
       .member = &SensorDesc::bandpass_transmission,
       .range = Range{0.0, 1.0, false, false},
       .meta = SensorKey::Meta::by_hand},
      {.key = "`ambient_spectrum_nm`, `ambient_spectrum_w_m2_nm`",
       .unit = "nm, W/m²/nm",
       .default_text = "–",
       .range_text = "increasing; >= 0",
       .meaning = "ambient light as a spectral irradiance at the surfaces (piecewise linear, zero outside the table): "
                  "`ambient_w_m2` becomes its integral over the bandpass (e.g. a measured sunlight spectrum such as "
                  "ASTM G173, which has the atmosphere's water band at 940 nm)"},
      {.key = "`ambient_blackbody_k`, `ambient_total_w_m2`",
       .unit = "K, W/m²",
       .default_text = "–",
       .range_text = "> 0, >= 0",
       .meaning = "ambient light as a blackbody of that temperature with that irradiance over all wavelengths (5778 K "
                  "for the sun's shape, without the atmosphere's absorption bands; 2856 K for incandescent light): "
                  "`ambient_w_m2` becomes its share in the bandpass"},
  };
  return keys;
}

std::string SensorKey::name() const {
  // "`fov_deg`" -> "fov_deg"
  return key.size() > 2 && key.front() == '`' && key.back() == '`' ? key.substr(1, key.size() - 2) : key;
}

void read_plain_sensor_keys(TableReader& r, SensorDesc& s) {
  for (const SensorKey& k : sensor_keys()) {
    const std::string name = k.name();
    std::visit(
        [&](auto member) {
          using Member = decltype(member);
          if constexpr (std::is_same_v<Member, double SensorDesc::*>)
            s.*member = r.number(name, s.*member, k.range);
          else if constexpr (std::is_same_v<Member, int SensorDesc::*>)
            s.*member = static_cast<int>(r.integer(name, s.*member, k.integer_min, k.integer_max));
          else if constexpr (std::is_same_v<Member, bool SensorDesc::*>)
            s.*member = r.boolean(name, s.*member);
          else if constexpr (std::is_same_v<Member, std::string SensorDesc::*>)
            s.*member = r.string(name, s.*member, k.words);
        },
        k.member);
  }
}

void write_plain_sensor_keys(const SensorDesc& s, nlohmann::json& out) {
  static const SensorDesc defaults;
  for (const SensorKey& k : sensor_keys()) {
    if (k.meta == SensorKey::Meta::by_hand) continue;
    const std::string name = k.name();
    std::visit(
        [&](auto member) {
          if constexpr (!std::is_same_v<decltype(member), std::monostate>)
            if (k.meta == SensorKey::Meta::always || s.*member != defaults.*member) out[name] = s.*member;
        },
        k.member);
  }
}

std::string describe_sensor_keys_markdown() {
  std::string out = "| key | unit | default | range | status | meaning |\n|---|---|---|---|---|---|\n";
  for (const SensorKey& k : sensor_keys())
    out += fmt::format("| {} | {} | {} | {} | done | {} |\n", k.key, k.unit, k.default_text, k.range_text, k.meaning);
  return out;
}

std::string describe_sensor_keys_text() {
  std::string out = "[sensor] keys (docs/scene-format.md):\n";
  auto plain = [](std::string t) {  // the Markdown's backticks out
    std::string o;
    for (char c : t)
      if (c != '`') o += c;
    return o;
  };
  for (const SensorKey& k : sensor_keys())
    out += fmt::format("  {} [{}] = {}  ({})\n      {}\n", plain(k.key), k.unit, plain(k.default_text),
                       plain(k.range_text), plain(k.meaning));
  return out;
}

}  // namespace tof
