#pragma once
// Renderers by name, as stages and materials: `sampling.renderer` picks one ("embree", the
// default). A backend (a GPU one, say) is a file that registers itself here and implements
// the Renderer interface; the Simulator and everything after it stay as they are.
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "tof/core/registry.h"
#include "tof/render/renderer.h"

namespace tof {

struct Scene;
struct SceneDesc;

class RendererRegistry {
 public:
  using Factory = std::function<std::unique_ptr<Renderer>(const Scene&)>;
  static RendererRegistry& global();
  void add(const std::string& name, std::string summary, Factory factory);
  bool has(const std::string& name) const { return entries_.has(name); }
  std::unique_ptr<Renderer> create(const std::string& name, const Scene& scene) const;
  // sampling.renderer names a registered renderer; else InputError at the key.
  void check(const SceneDesc& scene) const;
  std::vector<std::string> names() const;

 private:
  RendererRegistry() : entries_("renderer") {}
  struct Entry {
    std::string summary;
    Factory factory;
  };
  Registry<Entry> entries_;
};

}  // namespace tof
