#pragma once
// How each object's surfaces reflect, for any backend: the object's material (its keys'
// defaults from the material's declaration) or, with `material = "model"`, each of its model
// file's materials as the file says (glossy where it gives a specular part). The material
// models are made once per scene and shared by every instance that uses them.
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "tof/import/scene.h"
#include "tof/render/material.h"

namespace tof {

struct Surface {
  const MaterialModel* material = nullptr;
  SurfaceParams params;  // the albedo is the hit's reflectivity times albedo_scale
  float albedo_scale = 1.0f;
  bool lambertian = true;  // then its direct light is the sample's light_* fields
};

class SceneSurfaces {
 public:
  // Scenes built in code may leave the object descriptions out: their objects are diffuse.
  explicit SceneSurfaces(const Scene& scene);
  SceneSurfaces(const SceneSurfaces&) = delete;
  SceneSurfaces& operator=(const SceneSurfaces&) = delete;

  // Object `id`'s material (with material = "model": the diffuse one its mesh materials start from).
  const Surface& object(size_t id) const { return objects_[id]; }
  // With material = "model": one surface per material of `mesh`, a mesh of object `id`, in the
  // mesh's material order; empty otherwise.
  std::vector<Surface> by_material(size_t id, const Mesh& mesh) const;

 private:
  const MaterialModel* model(const std::string& name);

  std::map<std::string, std::unique_ptr<MaterialModel>> models_;
  std::vector<Surface> objects_;
  std::vector<bool> from_model_;
  const MaterialModel* glossy_ = nullptr;
};

}  // namespace tof
