#include "tof/render/renderer_registry.h"

#include "tof/core/error.h"
#include "tof/core/text.h"
#include "tof/scene/scene_desc.h"

#include "tof/render/embree_renderer.h"

namespace tof {

RendererRegistry& RendererRegistry::global() {
  static RendererRegistry* registry = [] {
    auto* r = new RendererRegistry;
    r->add("embree", "Embree 3 on the CPU: 16-wide camera packets, single-ray light paths",
           [](const Scene& scene) { return std::make_unique<EmbreeRenderer>(scene); });
    return r;
  }();
  return *registry;
}

void RendererRegistry::add(const std::string& name, std::string summary, Factory factory) {
  entries_.add(name, Entry{std::move(summary), std::move(factory)});
}

std::unique_ptr<Renderer> RendererRegistry::create(const std::string& name, const Scene& scene) const {
  return entries_.at(name).factory(scene);
}

void RendererRegistry::check(const SceneDesc& scene) const {
  const std::string& name = scene.sampling.renderer;
  if (!has(name)) throw InputError(scene.loc("sampling.renderer"), not_one_of("sampling.renderer", name, names()));
}

std::vector<std::string> RendererRegistry::names() const { return entries_.names(); }

}  // namespace tof
