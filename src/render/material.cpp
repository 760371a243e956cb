#include "tof/render/material.h"

#include <cmath>
#include <stdexcept>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "tof/core/error.h"
#include "tof/core/text.h"

namespace tof {

void register_builtin_materials(MaterialRegistry& registry);  // materials/registration.cpp

MaterialRegistry& MaterialRegistry::global() {
  static MaterialRegistry* registry = [] {
    auto* r = new MaterialRegistry;
    register_builtin_materials(*r);
    return r;
  }();
  return *registry;
}

void MaterialRegistry::add(MaterialInfo info, Factory factory) {
  const std::string name = info.name;
  entries_.add(name, Entry{std::move(info), std::move(factory)});
}

const MaterialInfo* MaterialRegistry::find(const std::string& name) const {
  const Entry* e = entries_.find(name);
  return e ? &e->info : nullptr;
}

std::unique_ptr<MaterialModel> MaterialRegistry::create(const std::string& name) const {
  return entries_.at(name).factory();
}

std::vector<std::string> MaterialRegistry::names() const { return entries_.names(); }

Eigen::Vector3f from_local(const Eigen::Vector3f& n, float x, float y, float z) {
  // Duff et al. 2017, "Building an orthonormal basis, revisited": branchless and continuous
  // except at n.z = 0's sign flip.
  const float sign = std::copysign(1.0f, n.z());
  const float a = -1.0f / (sign + n.z()), b = n.x() * n.y() * a;
  const Eigen::Vector3f t(1.0f + sign * n.x() * n.x() * a, sign * b, -sign * n.x());
  const Eigen::Vector3f s(b, sign + n.y() * n.y() * a, -n.y());
  return (x * t + y * s + z * n).normalized();
}

Eigen::Vector3f cosine_direction(const Eigen::Vector3f& n, float u0, float u1) {
  const float r = std::sqrt(u0), phi = float(2 * M_PI) * u1;
  return from_local(n, r * std::cos(phi), r * std::sin(phi), std::sqrt(std::max(0.0f, 1.0f - u0)));
}

void check_object_materials(const SceneDesc& scene) {
  const MaterialRegistry& registry = MaterialRegistry::global();
  std::vector<std::string> names = registry.names();
  names.push_back(kMaterialFromModel);
  for (size_t i = 0; i < scene.objects.size(); ++i) {
    const ObjectDesc& o = scene.objects[i];
    const std::string key = fmt::format("object.{}.", i);
    const MaterialInfo* info = registry.find(o.material);
    if (!info) {
      if (o.material == kMaterialFromModel) continue;  // its keys were checked when read
      throw InputError(scene.loc(key + "material"), not_one_of(key + "material", o.material, names));
    }
    auto key_applies = [&](const char* name, bool given, const std::optional<double>& default_value) {
      if (!given || default_value) return;
      std::vector<std::string> takers;
      for (const std::string& n : registry.names())
        if (const MaterialInfo* m = registry.find(n); (std::string(name) == "specular" ? m->specular : m->roughness))
          takers.push_back('"' + n + '"');
      throw InputError(scene.loc(key + name),
                       fmt::format("object '{}': {} applies to material {}; this object's material is \"{}\"", o.name,
                                   name, fmt::join(takers, " or "), o.material));
    };
    key_applies("specular", o.specular.has_value(), info->specular);
    key_applies("roughness", o.roughness.has_value(), info->roughness);
    if (!info->uses_albedo && o.nir_reflectivity)
      throw InputError(scene.loc(key + "nir_reflectivity"),
                       fmt::format("object '{}': material \"{}\" has no diffuse part; its reflectance is `specular`",
                                   o.name, o.material));
  }
}

}  // namespace tof
