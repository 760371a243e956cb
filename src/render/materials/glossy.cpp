// A glossy surface: a GGX microfacet lobe (Walter et al. 2007) with Smith's height-correlated
// masking-shadowing and Schlick's Fresnel, over a diffuse base that receives what the
// interface transmits on the way in and on the way out:
//   f_r = D G2 F(wo.h) / (4 cos_o cos_i) + (rho / pi) (1 - F(cos_o)) (1 - F(cos_i)).
// Both terms are symmetric in wo and wi (reciprocity). The specular lobe reflects at most what
// the Fresnel term gives (G2 <= G1), and the base at most (1 - F(cos_o)) rho (20/21)(1 - F0),
// so the albedo stays below 1 (tests/material_test.cpp checks it by quadrature).
// Directions are sampled from the mixture of D(h) cos(theta_h) and the cosine, which is the
// one-sample balance heuristic of multiple importance sampling (Veach 1997, 9.2.4): the pdf
// of a direction is the mixture of both strategies' densities, so neither lobe's
// direction is weighted by a density that cannot produce it.
#include <algorithm>
#include <cmath>

#include "tof/render/material.h"

namespace tof {
namespace {

float ggx_d(float alpha2, float cos_h) {
  const float c2 = cos_h * cos_h;
  const float t = c2 * (alpha2 - 1.0f) + 1.0f;
  return alpha2 / (float(M_PI) * t * t);
}

// Smith's Lambda for GGX at a direction with cosine c to the normal.
float smith_lambda(float alpha2, float c) {
  const float c2 = c * c, tan2 = std::max(0.0f, 1.0f - c2) / std::max(c2, 1e-12f);
  return 0.5f * (std::sqrt(1.0f + alpha2 * tan2) - 1.0f);
}

class Glossy final : public MaterialModel {
 public:
  float eval(const SurfaceParams& s, const Eigen::Vector3f& n, const Eigen::Vector3f& wo,
             const Eigen::Vector3f& wi) const override {
    const float cos_o = n.dot(wo), cos_i = n.dot(wi);
    if (cos_o <= 0 || cos_i <= 0) return 0.0f;
    const float alpha2 = s.roughness * s.roughness;
    const Eigen::Vector3f h = (wo + wi).normalized();
    const float cos_h = std::max(0.0f, n.dot(h));
    const float g2 = 1.0f / (1.0f + smith_lambda(alpha2, cos_o) + smith_lambda(alpha2, cos_i));
    const float specular = ggx_d(alpha2, cos_h) * g2 * schlick_fresnel(s.specular, wo.dot(h)) / (4 * cos_o * cos_i);
    const float base =
        s.albedo * float(M_1_PI) * (1 - schlick_fresnel(s.specular, cos_o)) * (1 - schlick_fresnel(s.specular, cos_i));
    return specular + base;
  }

  float diffuse_share(const SurfaceParams& s, const Eigen::Vector3f& n, const Eigen::Vector3f& wo,
                      const Eigen::Vector3f& wi) const override {
    const float cos_o = n.dot(wo), cos_i = n.dot(wi);
    if (cos_o <= 0 || cos_i <= 0) return 0.0f;
    const float base =
        s.albedo * float(M_1_PI) * (1 - schlick_fresnel(s.specular, cos_o)) * (1 - schlick_fresnel(s.specular, cos_i));
    const float total = eval(s, n, wo, wi);
    return total > 0 ? std::clamp(base / total, 0.0f, 1.0f) : 0.0f;
  }

  float pdf(const SurfaceParams& s, const Eigen::Vector3f& n, const Eigen::Vector3f& wo,
            const Eigen::Vector3f& wi) const override {
    const float cos_o = n.dot(wo), cos_i = n.dot(wi);
    if (cos_o <= 0 || cos_i <= 0) return 0.0f;
    const float alpha2 = s.roughness * s.roughness;
    const Eigen::Vector3f h = (wo + wi).normalized();
    const float p = specular_probability(s, cos_o);
    const float specular_pdf =
        ggx_d(alpha2, std::max(0.0f, n.dot(h))) * std::max(0.0f, n.dot(h)) / (4 * std::max(wo.dot(h), 1e-12f));
    return p * specular_pdf + (1 - p) * cos_i * float(M_1_PI);
  }

  std::optional<MaterialSample> sample(const SurfaceParams& s, const Eigen::Vector3f& n, const Eigen::Vector3f& wo,
                                       float u0, float u1, float u2) const override {
    const float cos_o = n.dot(wo);
    if (cos_o <= 0) return std::nullopt;
    MaterialSample out;
    if (u2 < specular_probability(s, cos_o)) {
      // A microfacet normal from D(h) cos(theta_h), then the mirror direction about it.
      const float alpha2 = s.roughness * s.roughness;
      const float cos2 = (1 - u0) / (1 + (alpha2 - 1) * u0);
      const float cos_h = std::sqrt(std::max(0.0f, cos2)), sin_h = std::sqrt(std::max(0.0f, 1 - cos2));
      const float phi = float(2 * M_PI) * u1;
      const Eigen::Vector3f h = from_local(n, sin_h * std::cos(phi), sin_h * std::sin(phi), cos_h);
      out.wi = (2.0f * wo.dot(h) * h - wo).normalized();
    } else {
      out.wi = cosine_direction(n, u0, u1);
    }
    const float cos_i = n.dot(out.wi);
    if (cos_i <= 0) return std::nullopt;
    out.pdf = pdf(s, n, wo, out.wi);
    if (!(out.pdf > 0)) return std::nullopt;
    out.weight = eval(s, n, wo, out.wi) * cos_i / out.pdf;
    return out;
  }

 private:
  // How often the specular lobe is sampled: its share of the reflected energy, roughly.
  static float specular_probability(const SurfaceParams& s, float cos_o) {
    const float f = schlick_fresnel(s.specular, cos_o);
    const float base = s.albedo * (1 - f);
    return f + base > 0 ? std::clamp(f / (f + base), 0.1f, 0.9f) : 0.5f;
  }
};

}  // namespace

void register_glossy(MaterialRegistry& r) {
  r.add(MaterialInfo{.name = "glossy",
                     .summary = "GGX microfacet reflection (alpha = `roughness`) with Schlick's Fresnel from "
                                "`specular` over a diffuse base of nir_reflectivity",
                     .uses_albedo = true,
                     .parameters = {{{"specular", "", 0.04, 0.0, 1.0, "reflectance at normal incidence (Schlick's F0)"},
                                     &SurfaceParams::specular},
                                    {{"roughness", "", 0.2, 1e-3, 1.0, "GGX alpha"}, &SurfaceParams::roughness}}},
        [] { return std::make_unique<Glossy>(); });
}

}  // namespace tof
