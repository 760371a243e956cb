// The materials' eval, pdf and sample against quadrature over the hemisphere: reciprocity,
// energy conservation, densities that integrate to one, and samples whose weights average to
// the albedo that eval() implies.
#include <gtest/gtest.h>

#include <cmath>

#include "tof/core/random.h"
#include "tof/import/scene.h"
#include "tof/render/material.h"
#include "tof/render/surfaces.h"
#include "tof/scene/scene_desc.h"

namespace tof {
namespace {

const Eigen::Vector3f kNormal(0, 0, 1);

Eigen::Vector3f direction(double theta, double phi) {
  return Eigen::Vector3f(float(std::sin(theta) * std::cos(phi)), float(std::sin(theta) * std::sin(phi)),
                         float(std::cos(theta)));
}

// Integral over the hemisphere of fn(wi) d omega, midpoint rule in (cos theta, phi).
template <class Fn>
double hemisphere(Fn&& fn, int n = 600) {
  double sum = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < 2 * n; ++j) {
      const double mu = (i + 0.5) / n, phi = M_PI * (j + 0.5) / n;
      sum += fn(direction(std::acos(mu), phi));
    }
  return sum * (1.0 / n) * (M_PI / n);
}

TEST(Materials, RegisteredWithTheirKeys) {
  const MaterialRegistry& r = MaterialRegistry::global();
  EXPECT_EQ(r.names(), (std::vector<std::string>{"diffuse", "glossy", "mirror"}));
  EXPECT_TRUE(r.find("diffuse")->parameters.empty());
  EXPECT_FALSE(r.find("diffuse")->parameter("specular"));
  EXPECT_EQ(r.find("glossy")->parameter("roughness")->default_value, 0.2);
  EXPECT_EQ(r.find("glossy")->parameter("roughness")->min, 1e-3);
  EXPECT_EQ(r.find("mirror")->parameter("specular")->default_value, 0.9);
  EXPECT_FALSE(r.find("mirror")->parameter("roughness"));
  EXPECT_TRUE(r.create("diffuse")->lambertian());
  EXPECT_TRUE(r.create("mirror")->purely_specular());
}

// An object's material keys reach the reflection model's SurfaceParams through the material's
// declaration: the value given, else the declared default.
TEST(Materials, DeclaredParametersReachTheSurface) {
  const Scene scene =
      build_scene(parse_scene_text("format = 1\n"
                                   "[[object]]\nshape = \"plane\"\nmaterial = \"glossy\"\nroughness = 0.4\n"
                                   "[[object]]\nshape = \"plane\"\nmaterial = \"glossy\"\n"
                                   "[[object]]\nshape = \"plane\"\nmaterial = \"mirror\"\nspecular = 0.5\n"
                                   "[[object]]\nshape = \"plane\"\nmaterial = \"mirror\"\n"
                                   "[[object]]\nshape = \"plane\"\n",
                                   "materials.toml"));
  const SceneSurfaces surfaces(scene);
  EXPECT_FLOAT_EQ(surfaces.object(0).params.roughness, 0.4f);
  EXPECT_FLOAT_EQ(surfaces.object(0).params.specular, 0.04f);
  EXPECT_FLOAT_EQ(surfaces.object(1).params.roughness, 0.2f);
  EXPECT_FLOAT_EQ(surfaces.object(2).params.specular, 0.5f);
  EXPECT_FLOAT_EQ(surfaces.object(3).params.specular, 0.9f);
  EXPECT_FALSE(surfaces.object(0).lambertian);
  EXPECT_TRUE(surfaces.object(4).lambertian);
  EXPECT_EQ(surfaces.object(0).material, surfaces.object(1).material);  // one model per material and scene
}

TEST(Materials, DiffuseIsLambert) {
  auto m = MaterialRegistry::global().create("diffuse");
  SurfaceParams s;
  s.albedo = 0.7f;
  const Eigen::Vector3f wo = direction(0.4, 0.3);
  EXPECT_FLOAT_EQ(m->eval(s, kNormal, wo, direction(1.0, 2.0)), 0.7f / float(M_PI));
  EXPECT_NEAR(hemisphere([&](const Eigen::Vector3f& wi) { return m->eval(s, kNormal, wo, wi) * wi.z(); }), 0.7, 1e-4);
  EXPECT_NEAR(hemisphere([&](const Eigen::Vector3f& wi) { return m->pdf(s, kNormal, wo, wi); }), 1.0, 1e-4);
}

TEST(Materials, GlossyIsReciprocalAndConservesEnergy) {
  auto m = MaterialRegistry::global().create("glossy");
  for (float roughness : {0.05f, 0.3f, 1.0f})
    for (float f0 : {0.04f, 0.5f, 1.0f}) {
      SurfaceParams s{1.0f, f0, roughness};  // a white base: the hardest case for the bound
      for (double theta_o : {0.0, 0.7, 1.3, 1.55}) {
        const Eigen::Vector3f wo = direction(theta_o, 0.0);
        for (double theta_i : {0.1, 0.7, 1.3})
          for (double phi : {0.0, 1.0, 3.0}) {
            const Eigen::Vector3f wi = direction(theta_i, phi);
            const float forward = m->eval(s, kNormal, wo, wi), backward = m->eval(s, kNormal, wi, wo);
            EXPECT_NEAR(forward, backward, 1e-5f * std::max(1.0f, forward)) << "reciprocity";
          }
        // Roughness 0.05 at F0 = 1 is a narrow peak: finer quadrature there.
        const int n = roughness < 0.1f ? 1200 : 300;
        const double albedo =
            hemisphere([&](const Eigen::Vector3f& wi) { return m->eval(s, kNormal, wo, wi) * wi.z(); }, n);
        EXPECT_LE(albedo, 1.0 + 2e-3) << "roughness " << roughness << " F0 " << f0 << " theta_o " << theta_o;
        EXPECT_GT(albedo, 0.0);
        const double density = hemisphere([&](const Eigen::Vector3f& wi) { return m->pdf(s, kNormal, wo, wi); }, n);
        // At most one: microfacet directions below the surface end the path.
        EXPECT_LE(density, 1.0 + 0.01) << "the sampling density";
        EXPECT_GT(density, 0.5);
      }
    }
}

TEST(Materials, GlossySamplesAverageToTheAlbedo) {
  auto m = MaterialRegistry::global().create("glossy");
  SurfaceParams s{0.6f, 0.04f, 0.3f};
  const Eigen::Vector3f wo = direction(0.8, 0.5);
  const double albedo = hemisphere([&](const Eigen::Vector3f& wi) { return m->eval(s, kNormal, wo, wi) * wi.z(); });
  double sum = 0;
  const int n = 400000;
  for (int i = 0; i < n; ++i) {
    const float u0 = float(random_uniform(1, i, 0)), u1 = float(random_uniform(1, i, 1)),
                u2 = float(random_uniform(1, i, 2));
    if (auto sample = m->sample(s, kNormal, wo, u0, u1, u2)) {
      EXPECT_NEAR(sample->pdf, m->pdf(s, kNormal, wo, sample->wi), 1e-4f * sample->pdf);
      sum += sample->weight;
    }
  }
  EXPECT_NEAR(sum / n, albedo, 0.01 * albedo);
}

TEST(Materials, MirrorReflectsTheFresnelShare) {
  auto m = MaterialRegistry::global().create("mirror");
  SurfaceParams s;
  s.specular = 0.9f;
  const Eigen::Vector3f wo = direction(0.6, 1.0);
  auto sample = m->sample(s, kNormal, wo, 0.3f, 0.7f, 0.1f);
  ASSERT_TRUE(sample);
  EXPECT_TRUE(sample->delta);
  EXPECT_NEAR((sample->wi - direction(0.6, 1.0 + M_PI)).norm(), 0.0, 1e-6);
  EXPECT_FLOAT_EQ(sample->weight, schlick_fresnel(0.9f, std::cos(0.6f)));
  EXPECT_EQ(m->eval(s, kNormal, wo, sample->wi), 0.0f) << "a delta lobe has no finite value";
}

}  // namespace
}  // namespace tof
