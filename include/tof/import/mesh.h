#pragma once
// Triangle meshes as the loaders produce them and the renderer consumes them.
#include <array>
#include <memory>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace tof {

struct Vec3f {
  float x = 0, y = 0, z = 0;
};

// An image's NIR reflectivity per texel (docs/scene-format.md, "Textures"): the texel's
// sRGB-decoded colour times the material's colour factor, by the NIR rule (mean of R, G, B).
enum class TextureWrap : uint8_t { repeat, clamp, mirror };
struct Texture {
  int width = 0, height = 0;
  // Row-major, row 0 the image's top row; shared by every material and part that uses the same
  // image with the same colour factor (an image is decoded once per model file).
  std::shared_ptr<const std::vector<float>> reflectivity;
  TextureWrap wrap_s = TextureWrap::repeat, wrap_t = TextureWrap::repeat;
  // Bilinear between texel centres, the texture coordinates (s, t) with t = 0 at the image's
  // bottom edge (OBJ, VRML97 and Assimp's convention), wrapped as the file says.
  float sample(float s, float t) const;
};

struct Material {
  std::string name;
  std::array<float, 3> diffuse_rgb{0.8f, 0.8f, 0.8f};
  float nir_reflectivity = 0.8f;
  // What the file says about specular reflection, used by `material = "model"` objects
  // (docs/scene-format.md, "Materials from model files"): Schlick's F0, GGX alpha and the share
  // of nir_reflectivity left to the diffuse base (1 - metallic). specular < 0: the file says
  // nothing of the kind, the surface is diffuse.
  float specular = -1.0f;
  float roughness = 1.0f;
  float diffuse_weight = 1.0f;
  int32_t texture = -1;  // index into Mesh::textures: its reflectivity replaces nir_reflectivity per hit
};

// The NIR reflectivity implied by a visible diffuse colour: the mean of its channels, clamped
// to [0, 1]. A visible colour does not determine NIR reflectance; this is a documented default
// that `nir_reflectivity` on the object overrides (docs/scene-format.md).
float nir_reflectivity_from_rgb(const std::array<float, 3>& rgb);

struct Mesh {
  std::vector<Vec3f> positions;
  std::vector<std::array<uint32_t, 3>> triangles;  // counter-clockwise seen from the front
  std::vector<Vec3f> normals;                      // per vertex, unit; empty: flat shading
  std::vector<uint32_t> triangle_material;         // index into materials, one per triangle
  std::vector<float> triangle_reflectivity;        // per-triangle NIR reflectivity
  std::vector<Material> materials;
  std::vector<std::array<float, 2>> uvs;  // per vertex texture coordinates (s, t); empty: none
  std::vector<uint32_t> triangle_part;    // the file's shape (VRML Shape, Assimp mesh) of each triangle; empty: all 0
  std::vector<Texture> textures;

  size_t triangle_count() const { return triangles.size(); }
  bool empty() const { return triangles.empty(); }

  // Appends the positions, normals and triangles of `other`, its vertices transformed by
  // `transform` (normals by its inverse transpose); the caller adds the per-triangle data.
  void append_geometry(Mesh other, const Eigen::Affine3d& transform = Eigen::Affine3d::Identity());

  // The NIR reflectivity at barycentric (b1, b2) of triangle `prim` (the hit's u, v): its
  // material's texture there, else the triangle's value.
  float reflectivity_at(uint32_t prim, float b1, float b2) const {
    if (textures.empty()) return triangle_reflectivity[prim];
    const int32_t texture = materials[triangle_material[prim]].texture;
    if (texture < 0) return triangle_reflectivity[prim];
    const auto& t = triangles[prim];
    const float b0 = 1.0f - b1 - b2;
    const auto &a = uvs[t[0]], &b = uvs[t[1]], &c = uvs[t[2]];
    return textures[size_t(texture)].sample(b0 * a[0] + b1 * b[0] + b2 * c[0], b0 * a[1] + b1 * b[1] + b2 * c[1]);
  }

  // Unit normal of triangle i from its winding.
  Eigen::Vector3f face_normal(size_t i) const;

  // Axis-aligned bounds, {min, max}.
  std::array<Eigen::Vector3f, 2> bounds() const;

  // Throws RuntimeError naming `what` when indices, counts or values are inconsistent.
  void check(const std::string& what) const;
};

}  // namespace tof
