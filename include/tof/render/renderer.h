#pragma once
// The renderer interface: fills the sample buffer of one image tile for one view (camera
// pose, lens, sample pattern, illuminators, time). EmbreeRenderer implements it on the CPU;
// a GPU backend would implement the same call.
#include <functional>
#include <memory>
#include <vector>

#include <Eigen/Geometry>

#include "tof/render/lens.h"
#include "tof/scene/light_profile.h"
#include "tof/render/pixel_samples.h"
#include "tof/render/sample_buffer.h"
#include "tof/scene/pose.h"
#include "tof/scene/scene_desc.h"

namespace tof {

struct Tile {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // pixels [x0, x1) x [y0, y1)
  int pixel_count() const { return (x1 - x0) * (y1 - y0); }
};

struct LightPlacement {
  Eigen::Vector3d position_world = Eigen::Vector3d::Zero();
  bool at_optical_centre = true;                           // co-located with the lens: it sees what the camera sees
  Eigen::Vector3d axis_world = Eigen::Vector3d(0, 0, -1);  // its emission axis (a cone's, a profile's)
  double cone_cos = -2.0;                                  // cosine of a cone light's half angle; -2: isotropic
  // A profile I(theta, phi) about axis_world (null: none); phi from x_world (= axis x y) towards y_world.
  std::shared_ptr<const LightProfile> profile;
  Eigen::Vector3d x_world = Eigen::Vector3d(1, 0, 0), y_world = Eigen::Vector3d(0, 1, 0);
  // The light's relative intensity towards `towards` (unit, from the light): 0 outside its
  // cone or profile, 1 for an isotropic light.
  float emission(const Eigen::Vector3f& towards) const;
};

// The scene's objects posed for one time, ready to trace: immutable, shareable between threads.
struct PosedScene {
  virtual ~PosedScene() = default;
  double time_s = 0;
  // Each rigidly moving piece's pose at time_s (an object, or an animated part of its model),
  // indexed as SampleBuffer::instance; the same pieces in the same order for every time, so
  // that a hit point can be carried to another time (optical and scene flow).
  std::vector<Eigen::Affine3d> instance_to_world;
};

struct View {
  std::shared_ptr<const PosedScene> scene;
  const Lens* lens = nullptr;
  const SamplePattern* pattern = nullptr;
  Pose camera_to_world;  // rig frame (x right, y up, -z forward) to world
  std::vector<LightPlacement> lights;
  bool shadows = true;
  SampleFields fields = SampleFields::all();  // what gather() fills in the SampleBuffer
  // Light transport beyond the direct path (the returns; sampling.bounces and
  // indirect_samples). Paths are a function of (path_key, pixel, sample, temporal_index), so
  // the exposures of one frame share them.
  int bounces = 0;
  int indirect_samples = 1;
  uint64_t path_key = 0;
  int temporal_index = 0;
};

class Renderer {
 public:
  virtual ~Renderer() = default;
  // The objects posed at a time (their tracks evaluated). Cheap: meshes are shared.
  virtual std::shared_ptr<const PosedScene> pose(double time_s) const = 0;
  // True when pose() gives the same scene for every time (nothing in it moves), so that a
  // caller can tell without posing.
  virtual bool static_scene() const { return false; }
  // Every sample of every pixel of `tile`; `out` is resized to tile pixels x pattern samples
  // and gets the view's fields.
  virtual void gather(const View& view, const Tile& tile, SampleBuffer& out) const = 0;
};

// Runs `gather` over the image in tiles of tile_px x tile_px, in parallel, and hands each
// filled tile to `consume` (called concurrently for different tiles). Memory is bounded by a
// tile's samples per thread, whatever the image size. tile_px = 0 picks a tile of about 256
// samples, which keeps a tile's buffer in the first-level caches.
void gather_image(const Renderer& renderer, const View& view,
                  const std::function<void(const Tile&, const SampleBuffer&)>& consume, int tile_px = 0);

// Places the scene's illuminators for a camera pose. `poses` are each light's at that time: a
// rig light's offset in the rig frame, a world light's world position; the orientation turns
// a world light's `direction` and `up` (identity, unless a model file carries the light).
std::vector<LightPlacement> place_lights(const std::vector<LightDesc>& lights, const std::vector<Pose>& poses,
                                         const Pose& camera_to_world);

}  // namespace tof
