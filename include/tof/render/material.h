#pragma once
// Reflection models for light transport (docs/physics.md, "Materials"): registered types with
// eval, sample and pdf, as pbrt's BxDFs and Mitsuba's BSDF plugins. A material works in the
// frame of the shading normal n, which faces the side the light path arrives from; all
// directions point away from the surface and are unit vectors.
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "tof/core/parameter.h"
#include "tof/core/registry.h"
#include "tof/scene/scene_desc.h"

namespace tof {

// The per-surface values a material reads: the object's keys and the hit's reflectivity.
struct SurfaceParams {
  float albedo = 0.8f;     // diffuse reflectance (nir_reflectivity)
  float specular = 0.04f;  // reflectance at normal incidence (Schlick's F0)
  float roughness = 0.2f;  // GGX alpha
};

struct MaterialSample {
  Eigen::Vector3f wi;  // the sampled direction, away from the surface
  float weight = 0;    // f_r cos(theta_i) / pdf: what the path's throughput is multiplied by
  float pdf = 0;       // solid-angle density (1 for a delta direction)
  bool delta = false;  // a perfect specular direction: eval() and pdf() cannot reach it
};

class MaterialModel {
 public:
  virtual ~MaterialModel() = default;
  // f_r(wo, wi) in 1/sr; zero where wi or wo lies below the surface, and for delta lobes.
  virtual float eval(const SurfaceParams& s, const Eigen::Vector3f& n, const Eigen::Vector3f& wo,
                     const Eigen::Vector3f& wi) const = 0;
  // The solid-angle density with which sample() picks wi (its non-delta part).
  virtual float pdf(const SurfaceParams& s, const Eigen::Vector3f& n, const Eigen::Vector3f& wo,
                    const Eigen::Vector3f& wi) const = 0;
  // A direction by importance of f_r cos from three uniform numbers in [0, 1); nothing when
  // the path ends (wi below the surface).
  virtual std::optional<MaterialSample> sample(const SurfaceParams& s, const Eigen::Vector3f& n,
                                               const Eigen::Vector3f& wo, float u0, float u1, float u2) const = 0;
  // True when every direction the material reflects into is a delta (a mirror): light
  // cannot reach it by next-event estimation.
  virtual bool purely_specular() const { return false; }
  // True for f_r = albedo / pi: radiometry then computes the direct light from the sample's
  // light_* fields by Lambert's law, and the renderer adds no direct return.
  virtual bool lambertian() const { return false; }
  // The share of f_r(wo, wi) that is diffuse (varies slowly over a surface, whatever the
  // direction it is seen from): the part of a sampled path's light that the indirect filter may
  // smooth over the surface. 1 for a Lambertian material; 0 (the default) keeps a material's
  // sampled light as traced.
  virtual float diffuse_share(const SurfaceParams& s, const Eigen::Vector3f& n, const Eigen::Vector3f& wo,
                              const Eigen::Vector3f& wi) const {
    return lambertian() ? 1.0f : 0.0f;
  }
};

// One key a material takes on an [[object]], declared like a stage's parameter: the scene
// reader keeps an object's numeric keys of no other meaning, the build step checks each
// against its material's declarations (name, range), the docs' material table lists them, and
// the value (or the default) goes into the SurfaceParams member `field`. A material with a new
// parameter is its own file plus, where no member fits, one in SurfaceParams.
struct MaterialParameter : NumberParameter {  // its name is the object's key
  float SurfaceParams::*field;
};

// What a material declares about itself; `tofsim materials` and docs/scene-format.md list it.
struct MaterialInfo {
  std::string name;
  std::string summary;
  bool uses_albedo = true;  // nir_reflectivity
  std::vector<MaterialParameter> parameters;
  const MaterialParameter* parameter(const std::string& key) const {
    for (const MaterialParameter& p : parameters)
      if (p.name == key) return &p;
    return nullptr;
  }
};

class MaterialRegistry {
 public:
  using Factory = std::function<std::unique_ptr<MaterialModel>()>;
  static MaterialRegistry& global();
  void add(MaterialInfo info, Factory factory);
  const MaterialInfo* find(const std::string& name) const;
  std::unique_ptr<MaterialModel> create(const std::string& name) const;
  std::vector<std::string> names() const;

 private:
  MaterialRegistry() : entries_("material") {}
  struct Entry {
    MaterialInfo info;
    Factory factory;
  };
  Registry<Entry> entries_;
};

// The objects' materials against the registry: a registered name (or "model"), and only the
// keys the material declares, each in its range (a key it does not use would silently change
// nothing). The build step's check (Simulator), before any model is loaded; InputError at the
// key.
void check_object_materials(const SceneDesc& scene);

// The materials and their parameters: `tofsim materials`, and its Markdown for the table of
// docs/scene-format.md.
std::string describe_materials_text(const MaterialRegistry& registry);
std::string describe_materials_markdown(const MaterialRegistry& registry);

// Schlick's approximation of the Fresnel reflectance at incidence cosine `cos_theta`.
inline float schlick_fresnel(float f0, float cos_theta) {
  const float m = 1.0f - (cos_theta < 0 ? 0.0f : cos_theta > 1 ? 1.0f : cos_theta);
  const float m2 = m * m;
  return f0 + (1.0f - f0) * m2 * m2 * m;
}

// A unit direction about n from the local coordinates (x, y, z), z along n.
Eigen::Vector3f from_local(const Eigen::Vector3f& n, float x, float y, float z);
// Cosine-weighted hemisphere direction about n, density cos / pi.
Eigen::Vector3f cosine_direction(const Eigen::Vector3f& n, float u0, float u1);

}  // namespace tof
