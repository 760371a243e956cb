#include "tof/import/shapes.h"

#include <cmath>

namespace tof {
namespace {

constexpr double kPi = 3.14159265358979323846;

uint32_t add_vertex(Mesh& m, double x, double y, double z, double nx, double ny, double nz) {
  m.positions.push_back({float(x), float(y), float(z)});
  m.normals.push_back({float(nx), float(ny), float(nz)});
  return static_cast<uint32_t>(m.positions.size() - 1);
}

// A disc at height y facing +y (up) or -y, as a fan around its centre.
void add_disc(Mesh& m, double radius, double y, bool up) {
  const double ny = up ? 1.0 : -1.0;
  uint32_t centre = add_vertex(m, 0, y, 0, 0, ny, 0);
  uint32_t first = static_cast<uint32_t>(m.positions.size());
  for (int i = 0; i < kCircleSegments; ++i) {
    double a = 2 * kPi * i / kCircleSegments;
    add_vertex(m, radius * std::sin(a), y, radius * std::cos(a), 0, ny, 0);
  }
  for (int i = 0; i < kCircleSegments; ++i) {
    uint32_t a = first + i, b = first + (i + 1) % kCircleSegments;
    // Angle a runs from +z towards +x: (a, b) around the centre faces +y.
    if (up)
      m.triangles.push_back({centre, a, b});
    else
      m.triangles.push_back({centre, b, a});
  }
}

}  // namespace

void assign_single_material(Mesh& mesh, const Material& material) {
  mesh.materials = {material};
  mesh.triangle_material.assign(mesh.triangles.size(), 0);
  mesh.triangle_reflectivity.assign(mesh.triangles.size(), material.nir_reflectivity);
}

Mesh make_plane(double width_m, double height_m) {
  Mesh m;
  double w = width_m / 2, h = height_m / 2;
  m.positions = {
      {float(-w), float(-h), 0}, {float(w), float(-h), 0}, {float(w), float(h), 0}, {float(-w), float(h), 0}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  assign_single_material(m, Material{"default"});
  return m;
}

Mesh make_box(double x_m, double y_m, double z_m) {
  Mesh m;
  const double h[3] = {x_m / 2, y_m / 2, z_m / 2};
  // Each face on its own four vertices so that flat shading has sharp edges.
  for (int axis = 0; axis < 3; ++axis) {
    for (int sign : {-1, 1}) {
      int u = (axis + 1) % 3, v = (axis + 2) % 3;  // u x v = axis direction
      uint32_t base = static_cast<uint32_t>(m.positions.size());
      for (auto [su, sv] : {std::pair{-1, -1}, {1, -1}, {1, 1}, {-1, 1}}) {
        double p[3];
        p[axis] = sign * h[axis];
        p[u] = su * h[u];
        p[v] = sv * h[v];
        m.positions.push_back({float(p[0]), float(p[1]), float(p[2])});
      }
      if (sign > 0) {
        m.triangles.push_back({base, base + 1, base + 2});
        m.triangles.push_back({base, base + 2, base + 3});
      } else {
        m.triangles.push_back({base, base + 2, base + 1});
        m.triangles.push_back({base, base + 3, base + 2});
      }
    }
  }
  assign_single_material(m, Material{"default"});
  return m;
}

Mesh make_sphere(double radius_m) {
  Mesh m;
  const int slices = kCircleSegments, stacks = kCircleSegments / 2;
  for (int j = 0; j <= stacks; ++j) {
    double theta = kPi * j / stacks;  // from +y (north pole) down
    for (int i = 0; i <= slices; ++i) {
      double phi = 2 * kPi * i / slices;
      double nx = std::sin(theta) * std::sin(phi), ny = std::cos(theta), nz = std::sin(theta) * std::cos(phi);
      add_vertex(m, radius_m * nx, radius_m * ny, radius_m * nz, nx, ny, nz);
    }
  }
  auto index = [&](int j, int i) { return static_cast<uint32_t>(j * (slices + 1) + i); };
  for (int j = 0; j < stacks; ++j) {
    for (int i = 0; i < slices; ++i) {
      uint32_t a = index(j, i), b = index(j + 1, i), c = index(j + 1, i + 1), d = index(j, i + 1);
      if (j != 0) m.triangles.push_back({a, b, d});
      if (j != stacks - 1) m.triangles.push_back({d, b, c});
    }
  }
  assign_single_material(m, Material{"default"});
  return m;
}

Mesh make_cylinder(double radius_m, double height_m, bool side, bool top, bool bottom) {
  Mesh m;
  const double h = height_m / 2;
  if (side) {
    uint32_t first = static_cast<uint32_t>(m.positions.size());
    for (int i = 0; i <= kCircleSegments; ++i) {
      double a = 2 * kPi * i / kCircleSegments, s = std::sin(a), c = std::cos(a);
      add_vertex(m, radius_m * s, -h, radius_m * c, s, 0, c);
      add_vertex(m, radius_m * s, h, radius_m * c, s, 0, c);
    }
    for (int i = 0; i < kCircleSegments; ++i) {
      uint32_t b0 = first + 2 * i, t0 = b0 + 1, b1 = b0 + 2, t1 = b0 + 3;
      m.triangles.push_back({b0, b1, t1});
      m.triangles.push_back({b0, t1, t0});
    }
  }
  if (top) add_disc(m, radius_m, h, true);
  if (bottom) add_disc(m, radius_m, -h, false);
  assign_single_material(m, Material{"default"});
  return m;
}

Mesh make_cone(double bottom_radius_m, double height_m, bool side, bool bottom) {
  Mesh m;
  const double h = height_m / 2, r = bottom_radius_m;
  if (side) {
    // The side's normal tilts up by the half-angle: (cos a * h, r, ...) normalised.
    const double len = std::sqrt(height_m * height_m + r * r);
    const double radial = height_m / len, up = r / len;
    // Split the side into rings so that each facet stays close to the cone.
    const int rings = 8;
    uint32_t first = static_cast<uint32_t>(m.positions.size());
    for (int k = 0; k <= rings; ++k) {
      double f = double(k) / rings;  // 0 at the base, 1 at the apex
      for (int i = 0; i <= kCircleSegments; ++i) {
        double a = 2 * kPi * (i + (k == rings ? 0.5 : 0.0)) / kCircleSegments, s = std::sin(a), c = std::cos(a);
        add_vertex(m, (1 - f) * r * s, -h + f * height_m, (1 - f) * r * c, radial * s, up, radial * c);
      }
    }
    auto index = [&](int k, int i) { return first + static_cast<uint32_t>(k * (kCircleSegments + 1) + i); };
    for (int k = 0; k < rings; ++k) {
      for (int i = 0; i < kCircleSegments; ++i) {
        uint32_t a = index(k, i), b = index(k, i + 1), c = index(k + 1, i + 1), d = index(k + 1, i);
        m.triangles.push_back({a, b, c});
        if (k + 1 < rings) m.triangles.push_back({a, c, d});
      }
    }
  }
  if (bottom) add_disc(m, r, -h, false);
  assign_single_material(m, Material{"default"});
  return m;
}

}  // namespace tof
