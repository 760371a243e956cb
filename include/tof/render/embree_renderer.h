#pragma once
// The Embree ray caster. Configure, then commit: the constructor builds one BVH per distinct
// mesh and a top-level scene made of instances only (one per object), after which the
// renderer is immutable and may be used from any number of threads.
#include <memory>

#include "tof/render/renderer.h"
#include "tof/scene/scene.h"

namespace tof {

class EmbreeRenderer final : public Renderer {
 public:
  explicit EmbreeRenderer(const Scene& scene);
  ~EmbreeRenderer() override;
  EmbreeRenderer(const EmbreeRenderer&) = delete;
  EmbreeRenderer& operator=(const EmbreeRenderer&) = delete;

  // Traces 16-wide packets, with shadow packets towards illuminators away from the lens.
  void gather(const View& view, const Tile& tile, SampleBuffer& out) const override;

  // The top-level Embree scene, for benchmarks that trace the same rays bare.
  void* embree_scene() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tof
