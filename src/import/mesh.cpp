#include "tof/import/mesh.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "tof/core/error.h"

namespace tof {

float nir_reflectivity_from_rgb(const std::array<float, 3>& rgb) {
  return std::clamp((rgb[0] + rgb[1] + rgb[2]) / 3.0f, 0.0f, 1.0f);
}

namespace {

// The same surface with every triangle on its own three vertices carrying its face normal:
// what a flat mesh becomes when it joins a mesh with vertex normals.
Mesh with_face_normals(const Mesh& flat) {
  Mesh out;
  out.materials = flat.materials;
  out.triangle_material = flat.triangle_material;
  out.triangle_reflectivity = flat.triangle_reflectivity;
  out.triangle_part = flat.triangle_part;
  out.textures = flat.textures;
  out.positions.reserve(flat.triangles.size() * 3);
  out.normals.reserve(flat.triangles.size() * 3);
  for (size_t i = 0; i < flat.triangles.size(); ++i) {
    Eigen::Vector3f n = flat.face_normal(i);
    uint32_t base = static_cast<uint32_t>(out.positions.size());
    for (uint32_t v : flat.triangles[i]) {
      out.positions.push_back(flat.positions[v]);
      out.normals.push_back({n.x(), n.y(), n.z()});
      if (!flat.uvs.empty()) out.uvs.push_back(flat.uvs[v]);
    }
    out.triangles.push_back({base, base + 1, base + 2});
  }
  return out;
}

}  // namespace

void Mesh::append_geometry(Mesh other, const Eigen::Affine3d& transform) {
  // Both parts must agree on whether vertices carry normals.
  if (!positions.empty() && normals.empty() && !other.normals.empty()) *this = with_face_normals(*this);
  if (!positions.empty() && !normals.empty() && other.normals.empty()) other = with_face_normals(other);

  const Eigen::Matrix3d normal_matrix = transform.linear().inverse().transpose();
  // A mirroring transform would turn fronts into backs: flip the windings back.
  const bool mirrored = transform.linear().determinant() < 0;
  for (Vec3f& p : other.positions) {
    Eigen::Vector3d q = transform * Eigen::Vector3d(p.x, p.y, p.z);
    p = {float(q.x()), float(q.y()), float(q.z())};
  }
  for (Vec3f& n : other.normals) {
    Eigen::Vector3d m = (normal_matrix * Eigen::Vector3d(n.x, n.y, n.z)).normalized();
    n = {float(m.x()), float(m.y()), float(m.z())};
  }
  if (mirrored)
    for (auto& t : other.triangles) std::swap(t[1], t[2]);
  if (positions.empty()) {
    // The common case of one big part: take its arrays instead of copying them.
    positions = std::move(other.positions);
    normals = std::move(other.normals);
    triangles = std::move(other.triangles);
    uvs = std::move(other.uvs);
    return;
  }
  const uint32_t vertex_base = static_cast<uint32_t>(positions.size());
  // Texture coordinates: both parts have them, or the part without gets (0, 0) (it has no texture).
  if (!uvs.empty() || !other.uvs.empty()) {
    uvs.resize(positions.size());
    if (other.uvs.empty()) other.uvs.assign(other.positions.size(), {0.0f, 0.0f});
    uvs.insert(uvs.end(), other.uvs.begin(), other.uvs.end());
  }
  positions.insert(positions.end(), other.positions.begin(), other.positions.end());
  normals.insert(normals.end(), other.normals.begin(), other.normals.end());
  triangles.reserve(triangles.size() + other.triangles.size());
  for (const auto& t : other.triangles)
    triangles.push_back({t[0] + vertex_base, t[1] + vertex_base, t[2] + vertex_base});
}

Eigen::Vector3f Mesh::face_normal(size_t i) const {
  const auto& t = triangles[i];
  auto p = [&](uint32_t k) { return Eigen::Vector3f(positions[k].x, positions[k].y, positions[k].z); };
  Eigen::Vector3f n = (p(t[1]) - p(t[0])).cross(p(t[2]) - p(t[0]));
  float len = n.norm();
  return len > 0 ? Eigen::Vector3f(n / len) : Eigen::Vector3f(0, 0, 1);
}

std::array<Eigen::Vector3f, 2> Mesh::bounds() const {
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(INFINITY), hi = Eigen::Vector3f::Constant(-INFINITY);
  for (const Vec3f& p : positions) {
    lo = lo.cwiseMin(Eigen::Vector3f(p.x, p.y, p.z));
    hi = hi.cwiseMax(Eigen::Vector3f(p.x, p.y, p.z));
  }
  return {lo, hi};
}

void Mesh::check(const std::string& what) const {
  const size_t n = positions.size();
  if (!normals.empty() && normals.size() != n)
    throw RuntimeError(fmt::format("{}: {} normals for {} vertices", what, normals.size(), n));
  if (triangle_material.size() != triangles.size() || triangle_reflectivity.size() != triangles.size())
    throw RuntimeError(fmt::format("{}: per-triangle data does not match the {} triangles", what, triangles.size()));
  for (const auto& t : triangles)
    for (uint32_t v : t)
      if (v >= n) throw RuntimeError(fmt::format("{}: triangle index {} out of range ({} vertices)", what, v, n));
  for (uint32_t m : triangle_material)
    if (m >= materials.size()) throw RuntimeError(fmt::format("{}: material index {} out of range", what, m));
  if (!uvs.empty() && uvs.size() != n)
    throw RuntimeError(fmt::format("{}: {} texture coordinates for {} vertices", what, uvs.size(), n));
  if (!triangle_part.empty() && triangle_part.size() != triangles.size())
    throw RuntimeError(
        fmt::format("{}: {} part indices for {} triangles", what, triangle_part.size(), triangles.size()));
  // A mesh carries the file's every material; only those its triangles use need coordinates
  // (a model whose textured meshes all move has a static part without any).
  std::vector<bool> used(materials.size(), false);
  for (uint32_t m : triangle_material) used[m] = true;
  for (size_t i = 0; i < materials.size(); ++i) {
    const Material& m = materials[i];
    if (m.texture < -1 || m.texture >= int32_t(textures.size()))
      throw RuntimeError(fmt::format("{}: texture index {} out of range", what, m.texture));
    if (m.texture >= 0 && used[i] && uvs.empty())
      throw RuntimeError(fmt::format("{}: a texture without texture coordinates", what));
  }
  for (const Texture& t : textures)
    if (t.width < 1 || t.height < 1 || !t.reflectivity || t.reflectivity->size() != size_t(t.width) * size_t(t.height))
      throw RuntimeError(fmt::format("{}: a texture's size does not match its texels", what));
  for (const auto& uv : uvs)
    if (!std::isfinite(uv[0]) || !std::isfinite(uv[1]))
      throw RuntimeError(fmt::format("{}: a texture coordinate is not a finite number", what));
  for (const Vec3f& p : positions)
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      throw RuntimeError(fmt::format("{}: a vertex is not a finite number", what));
}

namespace {

// Texel index along one axis for a coordinate in texels (texel centres at i + 1/2), wrapped.
int wrap_index(int i, int n, TextureWrap wrap) {
  switch (wrap) {
    case TextureWrap::clamp:
      return std::clamp(i, 0, n - 1);
    case TextureWrap::mirror: {
      const int period = 2 * n;
      int k = i % period;
      if (k < 0) k += period;
      return k < n ? k : period - 1 - k;
    }
    case TextureWrap::repeat:
      break;
  }
  int k = i % n;
  return k < 0 ? k + n : k;
}

}  // namespace

float Texture::sample(float s, float t) const {
  // Image x = s W, image row = (1 - t) H (row 0 at the top); texel centres at + 1/2.
  const double x = double(s) * width - 0.5, y = (1.0 - double(t)) * height - 0.5;
  const double fx = std::floor(x), fy = std::floor(y);
  const int x0 = int(fx), y0 = int(fy);
  const float wx = float(x - fx), wy = float(y - fy);
  const int c0 = wrap_index(x0, width, wrap_s), c1 = wrap_index(x0 + 1, width, wrap_s);
  const int r0 = wrap_index(y0, height, wrap_t), r1 = wrap_index(y0 + 1, height, wrap_t);
  const float* row0 = reflectivity->data() + size_t(r0) * width;
  const float* row1 = reflectivity->data() + size_t(r1) * width;
  return (row0[c0] * (1 - wx) + row0[c1] * wx) * (1 - wy) + (row1[c0] * (1 - wx) + row1[c1] * wx) * wy;
}

}  // namespace tof
