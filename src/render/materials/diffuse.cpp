// Lambert's law: f_r = rho / pi, sampled by the cosine.
#include <cmath>

#include "tof/render/material.h"

namespace tof {
namespace {

class Diffuse final : public MaterialModel {
 public:
  float eval(const SurfaceParams& s, const Eigen::Vector3f& n, const Eigen::Vector3f& wo,
             const Eigen::Vector3f& wi) const override {
    return n.dot(wo) > 0 && n.dot(wi) > 0 ? s.albedo * float(M_1_PI) : 0.0f;
  }
  float pdf(const SurfaceParams&, const Eigen::Vector3f& n, const Eigen::Vector3f&,
            const Eigen::Vector3f& wi) const override {
    return std::max(0.0f, n.dot(wi)) * float(M_1_PI);
  }
  std::optional<MaterialSample> sample(const SurfaceParams& s, const Eigen::Vector3f& n, const Eigen::Vector3f& wo,
                                       float u0, float u1, float) const override {
    if (n.dot(wo) <= 0) return std::nullopt;
    MaterialSample out;
    out.wi = cosine_direction(n, u0, u1);
    const float cos_i = n.dot(out.wi);
    if (cos_i <= 0) return std::nullopt;
    out.pdf = cos_i * float(M_1_PI);
    out.weight = s.albedo;  // (rho / pi) cos / (cos / pi)
    return out;
  }
  bool lambertian() const override { return true; }
};

}  // namespace

void register_diffuse(MaterialRegistry& r) {
  r.add(
      MaterialInfo{
          .name = "diffuse", .summary = "Lambertian: f_r = nir_reflectivity / pi; the default", .parameters = {}},
      [] { return std::make_unique<Diffuse>(); });
}

}  // namespace tof
