// Radiometry (Lambers, Hoberg and Kolb 2015; PHYSICS.md): photo-electrons per sample from each
// illuminator, and from ambient light.
#include <cmath>

#include "stages.h"

namespace tof {
namespace {

class Radiometry final : public SampleStage {
 public:
  void run(const StageContext& ctx, int exposure, const SampleBuffer& b, SampleValues& values, TapSums&,
           float) const override {
    const SensorDesc& s = ctx.scene->sensor;
    const auto& lights = ctx.scene->lights;
    const int n_lights = b.lights;
    const double duration_s = ctx.timing->exposures[size_t(exposure)].duration_s;
    const double pixel_area_m2 = s.pixel_pitch_um * 1e-6 * s.pixel_pitch_um * 1e-6;
    const double f_number_term = (s.aperture_mm / s.focal_length_mm) * (s.aperture_mm / s.focal_length_mm);
    // Electrons per unit image-plane irradiance (W/m^2) over the exposure, before cos^4.
    const double electrons_per_irradiance = (M_PI / 4) * f_number_term * pixel_area_m2 * s.fill_factor * duration_s *
                                            s.quantum_efficiency * (s.wavelength_nm * 1e-9) /
                                            (kPlanck_J_s * kSpeedOfLight_m_s);
    // Radiant intensity of each light (W/sr), and the cone's half-angle cosine.
    std::vector<double> intensity(n_lights), cone_cos(n_lights, -2.0);
    for (int l = 0; l < n_lights; ++l) {
      const LightDesc& light = lights[size_t(l)];
      if (light.cone_deg) {
        const double half = *light.cone_deg * M_PI / 360.0;
        intensity[l] = light.power_w / (2 * M_PI * (1 - std::cos(half)));
        cone_cos[l] = std::cos(half);
      } else {
        intensity[l] = light.power_w / (4 * M_PI);
      }
    }
    values.light_signal_e.assign(size_t(b.count) * n_lights, 0.0f);
    values.ambient_e.assign(size_t(b.count), 0.0f);
    for (int i = 0; i < b.count; ++i) {
      if (!b.hit[i]) continue;
      const double cos2 = double(b.cos_axis[i]) * b.cos_axis[i], cos4 = cos2 * cos2;
      // Lambertian: radiance = rho E / pi; image irradiance = radiance (pi/4)(D/f)^2 cos^4.
      const double per_irradiance = b.reflectivity[i] / M_PI * cos4 * electrons_per_irradiance;
      values.ambient_e[i] = float(s.ambient_w_m2 * per_irradiance);
      for (int l = 0; l < n_lights; ++l) {
        const size_t slot = size_t(i) * n_lights + l;
        if (!b.light_visible[slot]) continue;
        const double d = b.light_distance_m[slot];
        if (!(d > 0)) continue;
        // Cone lights emit along the optical axis; outside the cone nothing arrives. The
        // sample's chief-ray cosine approximates the emission angle for lights near the lens.
        if (cone_cos[l] > -1.5 && b.cos_axis[i] < cone_cos[l]) continue;
        const double irradiance = intensity[l] * b.light_cos[slot] / (d * d);
        values.light_signal_e[slot] = float(irradiance * per_irradiance);
      }
    }
  }
};

}  // namespace

void register_radiometry(StageRegistry& r) {
  r.add(StageInfo{"radiometry",
                  StageKind::sample,
                  "Photo-electrons N = eta Q lambda / (h c) per sample and illuminator: radiant intensity P / (4 pi) "
                  "(or P / (2 pi (1 - cos(cone/2))) inside a cone), inverse square, Lambert's cosine, NIR reflectivity "
                  "rho / pi, the optics factor (pi/4)(D/f)^2 cos^4, pixel area, fill factor and exposure; ambient "
                  "irradiance through the same chain. Uses the [sensor] and [[light]] keys.",
                  {},
                  {"hit", "reflectivity", "cos_axis", "light_distance_m", "light_cos", "light_visible"},
                  {"light_signal_e", "ambient_e"},
                  ""},
        StageRegistry::SampleFactory([](const StageParams&) { return std::make_unique<Radiometry>(); }));
}

}  // namespace tof
