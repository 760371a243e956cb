#include "tof/render/material.h"

#include <cmath>
#include <stdexcept>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "tof/core/error.h"
#include "tof/core/text.h"
#include "tof/scene/scene_keys.h"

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

namespace {

std::string range_text(const MaterialParameter& p) { return fmt::format("[{:g}, {:g}]", p.min, p.max); }

// The registered materials that declare `key`, quoted, for "applies to material ...".
std::vector<std::string> materials_with(const MaterialRegistry& registry, const std::string& key) {
  std::vector<std::string> out;
  for (const std::string& n : registry.names())
    if (registry.find(n)->parameter(key)) out.push_back('"' + n + '"');
  return out;
}

void check_parameter(const MaterialRegistry& registry, const SceneDesc& scene, size_t index, const std::string& key,
                     double value) {
  const ObjectDesc& o = scene.objects[index];
  const std::string path = fmt::format("object.{}.{}", index, key);
  const SourceLoc where = scene.loc(path);
  const std::vector<std::string> takers = materials_with(registry, key);
  if (o.material == kMaterialFromModel && !takers.empty())
    throw InputError(where, fmt::format("object '{}': material \"model\" takes {} from the model file", o.name, key));
  const MaterialInfo* info = registry.find(o.material);
  const MaterialParameter* p = info ? info->parameter(key) : nullptr;
  if (!p && !takers.empty())
    throw InputError(where, fmt::format("object '{}': {} applies to material {}; this object's material is \"{}\"",
                                        o.name, key, fmt::join(takers, " or "), o.material));
  if (!p) {
    // Neither an [[object]] key nor any material's: a typo of either.
    std::vector<std::string> candidates = object_key_names();
    if (info)
      for (const MaterialParameter& q : info->parameters) candidates.push_back(q.name);
    throw InputError(where, fmt::format("unknown key '{}'{}", path, did_you_mean(key, candidates)));
  }
  if (!(value >= p->min && value <= p->max))
    throw InputError(where, fmt::format("{} must be in {}, got {:g}", path, range_text(*p), value));
}

}  // namespace

void check_object_materials(const SceneDesc& scene) {
  const MaterialRegistry& registry = MaterialRegistry::global();
  std::vector<std::string> names = registry.names();
  names.push_back(kMaterialFromModel);
  for (size_t i = 0; i < scene.objects.size(); ++i) {
    const ObjectDesc& o = scene.objects[i];
    const std::string key = fmt::format("object.{}.", i);
    const MaterialInfo* info = registry.find(o.material);
    if (!info && o.material != kMaterialFromModel)
      throw InputError(scene.loc(key + "material"), not_one_of(key + "material", o.material, names));
    for (const auto& [name, value] : o.material_parameters) check_parameter(registry, scene, i, name, value);
    if (info && !info->uses_albedo && o.nir_reflectivity)
      throw InputError(scene.loc(key + "nir_reflectivity"),
                       fmt::format("object '{}': material \"{}\" has no diffuse part; its reflectance is `specular`",
                                   o.name, o.material));
  }
}

std::string describe_materials_markdown(const MaterialRegistry& registry) {
  std::string out =
      "| material | what it is | key | unit | default | range | meaning |\n|---|---|---|---|---|---|---|\n";
  for (const std::string& name : registry.names()) {
    const MaterialInfo& m = *registry.find(name);
    const std::string first = fmt::format("| `{}` | {} ", name, m.summary);
    if (m.parameters.empty()) out += first + "| – | | | | takes no keys |\n";
    for (size_t i = 0; i < m.parameters.size(); ++i) {
      const MaterialParameter& p = m.parameters[i];
      out += fmt::format("{}| `{}` | {} | `{:g}` | {} | {} |\n", i == 0 ? first : "| | ", p.name,
                         p.unit.empty() ? "–" : p.unit, p.default_value, range_text(p), p.meaning);
    }
  }
  out +=
      fmt::format("| `{}` | each of the model file's materials as the file says (below) | – | | | | takes no keys |\n",
                  kMaterialFromModel);
  return out;
}

std::string describe_materials_text(const MaterialRegistry& registry) {
  std::string out = "Materials ([[object]] material = NAME) and the keys each takes (docs/scene-format.md):\n";
  for (const std::string& name : registry.names()) {
    const MaterialInfo& m = *registry.find(name);
    out += fmt::format("  {}: {}\n", name, m.summary);
    for (const MaterialParameter& p : m.parameters)
      out += fmt::format("      {} [{}] = {:g}  (in {})  {}\n", p.name, p.unit.empty() ? "-" : p.unit, p.default_value,
                         range_text(p), p.meaning);
  }
  out += fmt::format(
      "  {}: each of the model file's materials as the file says (glossy where it gives a specular "
      "part, diffuse elsewhere); takes no keys\n",
      kMaterialFromModel);
  return out;
}

}  // namespace tof
