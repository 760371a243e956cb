// Radiometry (Lambers, Hoberg and Kolb 2015; docs/physics.md): photo-electrons per sample from each
// illuminator, and from ambient light.
#include <cmath>

#include "tof/core/target_clones.h"
#include "tof/scene/light_profile.h"
#include "tof/scene/ambient_light.h"
#include "stages.h"

namespace tof {
namespace {

// The one-light case as a loop the compiler vectorises (selects instead of branches).
TOF_TARGET_CLONES void one_light(int n, const uint8_t* __restrict hit, const float* __restrict cos_axis,
                                 const float* __restrict reflectivity, const float* __restrict distance,
                                 const float* __restrict light_cos, const uint8_t* __restrict visible, float intensity,
                                 float scale, float ambient, float* __restrict signal, float* __restrict ambient_e) {
  // Every load is unconditional (the values of a miss are zeros, not garbage): a load under a
  // condition keeps GCC from vectorising the loop.
  for (int i = 0; i < n; ++i) {
    const float cos2 = cos_axis[i] * cos_axis[i];
    const float lit_surface = reflectivity[i] * cos2 * cos2 * scale;
    const float per_irradiance = hit[i] ? lit_surface : 0.0f;
    ambient_e[i] = ambient * per_irradiance;
    const float d = distance[i];
    const float from_light = intensity * light_cos[i] / (d * d) * per_irradiance;
    const bool lit = (visible[i] != 0) & (d > 0);  // no short-circuit branches
    signal[i] = lit ? from_light : 0.0f;
  }
}

// The [sensor] keys the stage declares, by the names SensorDesc gives them.
struct RadiometrySensor {
  double aperture_mm, fill_factor, quantum_efficiency, wavelength_nm, bandpass_width_nm, bandpass_transmission,
      ambient_w_m2;
  // Ambient photons arrive at their own wavelength (photon energy h c / lambda): electrons per
  // ambient watt relative to the illumination's.
  double ambient_photons_per_signal_photon;
};

class Radiometry final : public SampleStage {
 public:
  explicit Radiometry(const StageParams& p)
      : s_{p.sensor_value("aperture_mm"),
           p.sensor_value("fill_factor"),
           p.sensor_value("quantum_efficiency"),
           p.sensor_value("wavelength_nm"),
           p.sensor_value("bandpass_width_nm"),
           p.sensor_value("bandpass_transmission"),
           p.sensor_value("ambient_w_m2"),
           p.sensor_desc ? ambient_photon_wavelength_nm(*p.sensor_desc) / p.sensor_value("wavelength_nm") : 1.0} {}
  void run(const StageContext& ctx, int exposure, const SampleBuffer& b, SampleValues& values, TapSums&,
           float) const override {
    const RadiometrySensor& s = s_;
    const auto& lights = *ctx.lights;
    const int n_lights = b.lights;
    const double duration_s = ctx.timing->exposures[size_t(exposure)].duration_s;
    // A pixel collects radiance L x (aperture area) x (its solid angle): 1 / (fx fy) sr at the
    // image centre, so (pi/4) D^2 / (fx fy) m^2 sr, which is (pi/4)(D/f)^2 pitch^2 when f / pitch
    // = fx. Off the centre the solid angle is cos^3 / det(J_distortion) of that and the
    // aperture's foreshortening adds a cos: cos^4 / det(J) (docs/physics.md).
    const Intrinsics& k = ctx.lens->intrinsics();
    const double aperture_m = s.aperture_mm * 1e-3;
    const double collection_m2_sr = (M_PI / 4) * aperture_m * aperture_m / (k.fx * k.fy);
    // Electrons per unit radiance (W / m^2 / sr) over the exposure, before cos^4 / det(J).
    // A bandpass filter passes its transmission of the signal and of the ambient light alike.
    const double filter = s.bandpass_width_nm > 0 ? s.bandpass_transmission : 1.0;
    const double electrons_per_radiance = collection_m2_sr * s.fill_factor * duration_s * s.quantum_efficiency *
                                          (s.wavelength_nm * 1e-9) / (kPlanck_J_s * kSpeedOfLight_m_s) * filter;
    // Radiant intensity of each light (W/sr).
    if (n_lights > 16) throw std::logic_error("at most 16 illuminators");
    double intensity[16];
    for (int l = 0; l < n_lights; ++l) {
      const LightDesc& light = lights[size_t(l)];
      if (light.profile) {
        intensity[l] = light.power_w / light.profile->integral_sr();  // the renderer applies p(theta, phi)
      } else if (light.cone_deg) {
        const double half = *light.cone_deg * M_PI / 360.0;
        intensity[l] = light.power_w / (2 * M_PI * (1 - std::cos(half)));
      } else {
        intensity[l] = light.power_w / (4 * M_PI);
      }
    }
    values.light_signal_e.resize(size_t(b.count) * n_lights);
    values.ambient_e.resize(size_t(b.count));
    const float per_irradiance_scale = float(electrons_per_radiance / M_PI);
    const float ambient = float(s.ambient_w_m2 * s.ambient_photons_per_signal_photon);
    float light_intensity[16];
    for (int l = 0; l < n_lights; ++l) light_intensity[l] = float(intensity[l]);
    float* signal = values.light_signal_e.data();
    float* ambient_e = values.ambient_e.data();
    if (b.has_returns()) {
      // Each return's radiance at the surface towards the camera, per unit radiant intensity,
      // through the same optics as the direct light: L (pi/4) D^2 / (fx fy) cos^4 (/ det(J) below).
      values.return_signal_e.resize(b.returns.size());
      const float per_radiance = float(electrons_per_radiance);
      for (int i = 0; i < b.count; ++i) {
        const float cos2 = b.cos_axis[i] * b.cos_axis[i];
        for (uint32_t r = b.return_begin[size_t(i)]; r < b.return_begin[size_t(i) + 1]; ++r) {
          const PathReturn& path = b.returns[r];
          values.return_signal_e[r] = light_intensity[path.light] * path.gain_per_m2 * cos2 * cos2 * per_radiance;
        }
      }
    } else {
      values.return_signal_e.clear();
    }
    // Under distortion each sample's solid angle scales by 1 / det(J).
    auto apply_area_scale = [&] {
      if (b.pixel_area_scale.empty()) return;
      for (int i = 0; i < b.count; ++i) {
        const float scale = b.pixel_area_scale[size_t(i)];
        ambient_e[i] *= scale;
        for (int l = 0; l < n_lights; ++l) signal[size_t(i) * n_lights + l] *= scale;
        if (b.has_returns())
          for (uint32_t r = b.return_begin[size_t(i)]; r < b.return_begin[size_t(i) + 1]; ++r)
            values.return_signal_e[r] *= scale;
      }
    };
    if (n_lights == 1) {
      one_light(b.count, b.hit.data(), b.cos_axis.data(), b.reflectivity.data(), b.light_distance_m.data(),
                b.light_cos.data(), b.light_visible.data(), light_intensity[0], per_irradiance_scale, ambient, signal,
                ambient_e);
      apply_area_scale();
      return;
    }
    for (int i = 0; i < b.count; ++i) {
      // Lambertian: radiance = rho E / pi; image irradiance = radiance (pi/4)(D/f)^2 cos^4.
      const float cos2 = b.cos_axis[i] * b.cos_axis[i];
      const float per_irradiance = b.hit[i] ? b.reflectivity[i] * cos2 * cos2 * per_irradiance_scale : 0.0f;
      ambient_e[i] = ambient * per_irradiance;
      for (int l = 0; l < n_lights; ++l) {
        const size_t slot = size_t(i) * n_lights + l;
        const float d = b.light_distance_m[slot];
        // (light_visible is 0 outside a cone light's cone: the renderer knows where it points.)
        const bool lit = b.light_visible[slot] && d > 0;
        signal[slot] = lit ? light_intensity[l] * b.light_cos[slot] / (d * d) * per_irradiance : 0.0f;
      }
    }
    apply_area_scale();
  }

 private:
  RadiometrySensor s_;
};

}  // namespace

void register_radiometry(StageRegistry& r) {
  r.add(
      StageInfo{
          .name = "radiometry",
          .kind = StageKind::sample,
          .summary =
              "Photo-electrons N = eta Q lambda / (h c) per sample and illuminator: radiant intensity P / (4 pi) "
              "(or P / (2 pi (1 - cos(cone/2))) inside a cone), inverse square, Lambert's cosine, NIR reflectivity "
              "rho / pi, the optics factor (pi/4)(D/f)^2 cos^4, pixel area, fill factor and exposure; ambient "
              "irradiance through the same chain, its photons counted at their own wavelength (the ambient "
              "spectrum's photon-weighted mean in the bandpass, the band's centre for a flat ambient_w_m2); each "
              "further light path (a return: sampling.bounces, or a material "
              "other "
              "than diffuse) by its radiance per unit intensity through the same optics. Uses the [sensor] and "
              "[[light]] keys.",
          .parameters = {},
          .reads = {"hit", "reflectivity", "cos_axis", "light_distance_m", "light_cos", "light_visible", "returns"},
          .writes = {"light_signal_e", "ambient_e", "return_signal_e"},
          .sensor_keys = {"aperture_mm", "fill_factor", "quantum_efficiency", "wavelength_nm", "bandpass_width_nm",
                          "bandpass_transmission", "ambient_w_m2", "bandpass_centre_nm", "ambient_spectrum_nm",
                          "ambient_spectrum_w_m2_nm", "ambient_blackbody_k", "ambient_total_w_m2"},
          .example = ""},
      StageRegistry::SampleFactory([](const StageParams& p) { return std::make_unique<Radiometry>(p); }));
}

}  // namespace tof
