#include "tof/render/surfaces.h"

#include "tof/scene/scene_desc.h"

namespace tof {

const MaterialModel* SceneSurfaces::model(const std::string& name) {
  std::unique_ptr<MaterialModel>& m = models_[name];
  if (!m) m = MaterialRegistry::global().create(name);
  return m.get();
}

SceneSurfaces::SceneSurfaces(const Scene& scene) {
  const MaterialRegistry& registry = MaterialRegistry::global();
  for (size_t id = 0; id < scene.objects.size(); ++id) {
    const ObjectDesc desc = id < scene.desc.objects.size() ? scene.desc.objects[id] : ObjectDesc{};
    const bool from_model = desc.material == kMaterialFromModel;
    Surface surface;
    surface.material = model(from_model ? "diffuse" : desc.material);
    surface.lambertian = surface.material->lambertian();
    if (!from_model) {
      // A key the material does not declare keeps these (no model reads them then).
      surface.params.specular = 0.0f;
      surface.params.roughness = 1.0f;
      for (const MaterialParameter& p : registry.find(desc.material)->parameters) {
        const auto given = desc.material_parameters.find(p.name);
        surface.params.*p.field = float(given != desc.material_parameters.end() ? given->second : p.default_value);
      }
    } else if (!glossy_) {
      glossy_ = model("glossy");
    }
    objects_.push_back(surface);
    from_model_.push_back(from_model);
  }
}

std::vector<Surface> SceneSurfaces::by_material(size_t id, const Mesh& mesh) const {
  std::vector<Surface> out;
  if (!from_model_[id]) return out;
  for (const Material& m : mesh.materials) {
    Surface s = objects_[id];
    if (m.specular >= 0) {
      s.material = glossy_;
      s.lambertian = false;
      s.params.specular = m.specular;
      s.params.roughness = m.roughness;
      s.albedo_scale = m.diffuse_weight;
    }
    out.push_back(s);
  }
  return out;
}

}  // namespace tof
