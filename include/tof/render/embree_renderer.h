#pragma once
// The Embree ray caster. Configure, then commit: the constructor builds one BVH per distinct
// mesh and a top-level scene made of instances only (one per object), after which the
// renderer is immutable and may be used from any number of threads.
#include <memory>

#include "tof/render/renderer.h"
#include "tof/import/scene.h"

namespace tof {

class EmbreeRenderer final : public Renderer {
 public:
  explicit EmbreeRenderer(const Scene& scene);
  ~EmbreeRenderer() override;
  EmbreeRenderer(const EmbreeRenderer&) = delete;
  EmbreeRenderer& operator=(const EmbreeRenderer&) = delete;

  // A top-level scene of instances at their poses for the time; the same one for every time
  // when nothing moves.
  std::shared_ptr<const PosedScene> pose(double time_s) const override;
  bool static_scene() const override;
  // Traces 16-wide packets, with shadow packets towards illuminators away from the lens.
  void gather(const View& view, const Tile& tile, SampleBuffer& out) const override;

  // The top-level Embree scene of a posed scene, for benchmarks that trace the same rays bare.
  static void* embree_scene(const PosedScene& posed);

  // Rays cast since construction, by kind, for benchmarks (counted per tile, not per ray).
  struct RayCounts {
    uint64_t camera = 0;    // camera rays (16-wide packets)
    uint64_t indirect = 0;  // path continuations and image-source probes (single rays)
    uint64_t shadow = 0;    // shadow rays (packets towards lights away from the lens, and single rays)
  };
  RayCounts ray_counts() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tof
