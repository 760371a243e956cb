// A perfect mirror: a delta lobe in the reflected direction with Schlick's Fresnel
// reflectance. Next-event estimation cannot reach a point light through it; the path tracer
// handles planar mirrors by image sources (docs/physics.md).
#include <cmath>

#include "tof/render/material.h"

namespace tof {
namespace {

class Mirror final : public MaterialModel {
 public:
  float eval(const SurfaceParams&, const Eigen::Vector3f&, const Eigen::Vector3f&,
             const Eigen::Vector3f&) const override {
    return 0.0f;
  }
  float pdf(const SurfaceParams&, const Eigen::Vector3f&, const Eigen::Vector3f&,
            const Eigen::Vector3f&) const override {
    return 0.0f;
  }
  std::optional<MaterialSample> sample(const SurfaceParams& s, const Eigen::Vector3f& n, const Eigen::Vector3f& wo,
                                       float, float, float) const override {
    const float cos_o = n.dot(wo);
    if (cos_o <= 0) return std::nullopt;
    MaterialSample out;
    out.wi = (2.0f * cos_o * n - wo).normalized();
    out.weight = schlick_fresnel(s.specular, cos_o);
    out.pdf = 1.0f;
    out.delta = true;
    return out;
  }
  bool purely_specular() const override { return true; }
};

}  // namespace

void register_mirror(MaterialRegistry& r) {
  r.add(MaterialInfo{.name = "mirror",
                     .summary = "perfect specular reflection with Schlick's Fresnel from `specular`; "
                                "nir_reflectivity is unused",
                     .uses_albedo = false,
                     .parameters = {{{"specular", "", 0.9, 0.0, 1.0, "reflectance at normal incidence (Schlick's F0)"},
                                     &SurfaceParams::specular}}},
        [] { return std::make_unique<Mirror>(); });
}

}  // namespace tof
