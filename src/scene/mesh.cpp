#include "tof/scene/mesh.h"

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
  out.positions.reserve(flat.triangles.size() * 3);
  out.normals.reserve(flat.triangles.size() * 3);
  for (size_t i = 0; i < flat.triangles.size(); ++i) {
    Eigen::Vector3f n = flat.face_normal(i);
    uint32_t base = static_cast<uint32_t>(out.positions.size());
    for (uint32_t v : flat.triangles[i]) {
      out.positions.push_back(flat.positions[v]);
      out.normals.push_back({n.x(), n.y(), n.z()});
    }
    out.triangles.push_back({base, base + 1, base + 2});
  }
  return out;
}

}  // namespace

void Mesh::append(const Mesh& other_in, const Eigen::Affine3d& transform) {
  // Both parts must agree on whether vertices carry normals.
  const bool this_has_geometry = !positions.empty();
  if (this_has_geometry && normals.empty() && !other_in.normals.empty()) *this = with_face_normals(*this);
  Mesh converted;
  const Mesh* other = &other_in;
  if (this_has_geometry && !normals.empty() && other_in.normals.empty()) {
    converted = with_face_normals(other_in);
    other = &converted;
  }

  const uint32_t vertex_base = static_cast<uint32_t>(positions.size());
  const uint32_t material_base = static_cast<uint32_t>(materials.size());
  const Eigen::Matrix3d normal_matrix = transform.linear().inverse().transpose();
  // A mirroring transform would turn fronts into backs: flip the windings back.
  const bool mirrored = transform.linear().determinant() < 0;

  positions.reserve(positions.size() + other->positions.size());
  for (const Vec3f& p : other->positions) {
    Eigen::Vector3d q = transform * Eigen::Vector3d(p.x, p.y, p.z);
    positions.push_back({float(q.x()), float(q.y()), float(q.z())});
  }
  for (const Vec3f& n : other->normals) {
    Eigen::Vector3d m = (normal_matrix * Eigen::Vector3d(n.x, n.y, n.z)).normalized();
    normals.push_back({float(m.x()), float(m.y()), float(m.z())});
  }
  triangles.reserve(triangles.size() + other->triangles.size());
  for (const auto& t : other->triangles) {
    if (mirrored) triangles.push_back({t[0] + vertex_base, t[2] + vertex_base, t[1] + vertex_base});
    else triangles.push_back({t[0] + vertex_base, t[1] + vertex_base, t[2] + vertex_base});
  }
  for (uint32_t m : other->triangle_material) triangle_material.push_back(m + material_base);
  triangle_reflectivity.insert(triangle_reflectivity.end(), other->triangle_reflectivity.begin(),
                               other->triangle_reflectivity.end());
  materials.insert(materials.end(), other->materials.begin(), other->materials.end());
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
  for (const Vec3f& p : positions)
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      throw RuntimeError(fmt::format("{}: a vertex is not a finite number", what));
}

}  // namespace tof
