#pragma once
// The gathering stage's output for one tile: every sample of every pixel, as structure of
// arrays (the paper's "gathering fragment program" output, per ray instead of per fragment).
// Positions and normals are in the world frame; normals face the camera.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "tof/import/mesh.h"

namespace tof {

// The per-sample values a consumer reads, so that the renderer fills only those: writing
// all of them costs as much as Embree's own tracing of a coherent ray. pixel, sample,
// weight, hit and cos_axis are always filled.
enum class SampleField : uint32_t {
  distance_m = 1u << 0,
  depth_m = 1u << 1,
  position = 1u << 2,
  normal = 1u << 3,
  geometric_normal = 1u << 4,
  object_id = 1u << 5,
  material_id = 1u << 6,
  reflectivity = 1u << 7,
  lights = 1u << 8,   // light_distance_m, light_cos and light_visible
  returns = 1u << 9,  // return_begin and returns: light beyond the direct Lambertian path
  part_id = 1u << 10,
  instance = 1u << 11,  // the posed scene's instance hit (PosedScene::instance_to_world)
};

// One light path that reaches a sample's surface point x_0 (docs/physics.md, "Light
// transport"): from illuminator `light` over `path_m` metres of optical path in total
// (illuminator -> surfaces -> optical centre) with radiance at x_0 towards the camera of
// `gain_per_m2` times the illuminator's radiant intensity (W/m^2/sr per W/sr).
// `smooth_share` / 255 of it is light that the indirect filter may smooth over x_0's surface: a
// Monte Carlo path's (1 .. bounces reflections drawn at random) as far as x_0 reflects it
// diffusely (MaterialModel::diffuse_share of its first direction: 255 on a Lambertian surface,
// 0 on a mirror). Exact returns (a non-Lambertian surface's direct light, light through planar
// mirrors) have 0; the sample stages keep the two parts apart for the filter.
struct PathReturn {
  float path_m = 0;
  float gain_per_m2 = 0;
  uint16_t light = 0;
  uint8_t smooth_share = 0;
  static constexpr float kSmoothShareUnit = 1.0f / 255.0f;
  // The smooth share of `value` (this return's electrons): all of it at 255, none at 0.
  template <class T>
  T smooth_part(T value) const {
    return smooth_share == 255 ? value : value * T(float(smooth_share) * kSmoothShareUnit);
  }
};

class SampleFields {
 public:
  static SampleFields all() { return SampleFields(0xFFFu); }
  static SampleFields none() { return SampleFields(0u); }
  // The field of a SampleBuffer member's name ("light_cos" -> lights); nothing for the
  // always-filled members and for names that are not SampleBuffer members.
  static std::optional<SampleField> named(const std::string& name);

  bool has(SampleField f) const { return (bits_ & uint32_t(f)) != 0; }
  SampleFields& add(SampleField f) {
    bits_ |= uint32_t(f);
    return *this;
  }
  SampleFields& add(SampleFields other) {
    bits_ |= other.bits_;
    return *this;
  }
  bool operator==(const SampleFields&) const = default;

 private:
  explicit SampleFields(uint32_t bits) : bits_(bits) {}
  uint32_t bits_;
};

// A value the gathering stage provides per sample, by the name sample stages declare in their
// `reads`. The one list of them: the pipeline's wiring, SampleFields::named and
// docs/stages.md come from it.
struct SampleValueInfo {
  std::string name;
  std::optional<SampleField> field;  // what fills it; none: always filled
  std::string unit;
  std::string meaning;
};
const std::vector<SampleValueInfo>& gathered_sample_values();

struct SampleBuffer {
  // Arrays are padded to whole packets of this many samples, so that the renderer's packet
  // loops may write every lane; entries past `count` mean nothing.
  static constexpr int kPadding = 16;

  int count = 0;                              // samples in use
  int lights = 0;                             // illuminators per sample
  SampleFields fields = SampleFields::all();  // which of the members below are filled

  std::vector<int32_t> pixel;           // image pixel index v * W + u
  std::vector<uint16_t> sample;         // index into the SamplePattern
  std::vector<float> weight;            // the pattern's weight of this sample (sums to 1 per pixel)
  std::vector<uint8_t> hit;             // 1 when the ray hit a surface; the rest is then valid
  std::vector<float> cos_axis;          // cosine between the pixel's chief ray and the optical axis
  std::vector<float> pixel_area_scale;  // under lens distortion (else empty): the undistorted
                                        // image-plane area per unit pixel area at the sample,
                                        // 1 / det(J); the pixel's solid angle scales with it
  std::vector<float> distance_m;        // radial distance from the optical centre (thin lens: the
                                        // equal-optical-path distance, see docs/physics.md)
  std::vector<float> depth_m;           // z of the hit in the OpenCV camera frame
  std::vector<Vec3f> position;          // hit point
  std::vector<Vec3f> normal;            // shading normal
  std::vector<Vec3f> geometric_normal;
  std::vector<int32_t> object_id;     // -1 for no hit
  std::vector<int32_t> part_id;       // the model file's shape hit (Mesh::triangle_part); -1 for no hit
  std::vector<uint32_t> material_id;  // index into the object's mesh materials
  std::vector<int32_t> instance;      // index into the posed scene's instance_to_world; -1 for no hit
  std::vector<float> reflectivity;    // NIR reflectivity at the hit
  // Per sample and illuminator, at [sample * lights + light]:
  std::vector<float> light_distance_m;  // |L - P|
  std::vector<float> light_cos;         // cosine between the normal and the direction to L, >= 0
  std::vector<uint8_t> light_visible;   // 1 when nothing blocks P from L and P reflects L's
                                        // light by Lambert's law (other materials' direct
                                        // light is one of the sample's returns)
  // The sample's further returns, when the scene has any (sampling.bounces > 0 or a material
  // other than "diffuse"): those of sample i are returns[return_begin[i] .. return_begin[i + 1]).
  // Empty otherwise. The light_* fields are the direct return of a Lambertian surface.
  std::vector<uint32_t> return_begin;
  std::vector<PathReturn> returns;

  // Sizes the filled members for `samples` samples (padded) and empties the others.
  void resize(int samples, int light_count, SampleFields wanted = SampleFields::all());
  bool has_returns() const { return !return_begin.empty(); }
};

}  // namespace tof
