#include "tof/import/shapes.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace tof;

namespace {

Eigen::Vector3f at(const Mesh& m, uint32_t i) { return {m.positions[i].x, m.positions[i].y, m.positions[i].z}; }

// Largest relative deviation from radius r over a barycentric grid on every triangle.
double max_sphere_deviation(const Mesh& m, double r) {
  double worst = 0;
  for (const auto& t : m.triangles) {
    for (int i = 0; i <= 6; ++i)
      for (int j = 0; i + j <= 6; ++j) {
        double a = i / 6.0, b = j / 6.0;
        Eigen::Vector3f p = float(1 - a - b) * at(m, t[0]) + float(a) * at(m, t[1]) + float(b) * at(m, t[2]);
        worst = std::max(worst, std::abs(p.norm() - r) / r);
      }
  }
  return worst;
}

// Every face normal must point away from the centre of a convex, centred solid.
void expect_outward(const Mesh& m) {
  for (size_t i = 0; i < m.triangles.size(); ++i) {
    const auto& t = m.triangles[i];
    Eigen::Vector3f centroid = (at(m, t[0]) + at(m, t[1]) + at(m, t[2])) / 3.0f;
    ASSERT_GT(m.face_normal(i).dot(centroid), 0.0f) << "triangle " << i << " faces inwards";
  }
}

}  // namespace

TEST(Shapes, PlaneFacesPlusZWithGivenSize) {
  Mesh m = make_plane(4.0, 3.0);
  ASSERT_EQ(m.triangle_count(), 2u);
  for (size_t i = 0; i < 2; ++i) EXPECT_NEAR(m.face_normal(i).z(), 1.0f, 1e-6);
  auto [lo, hi] = m.bounds();
  EXPECT_FLOAT_EQ(lo.x(), -2.0f);
  EXPECT_FLOAT_EQ(hi.y(), 1.5f);
  EXPECT_FLOAT_EQ(hi.z(), 0.0f);
}

TEST(Shapes, BoxIsCentredAndOutward) {
  Mesh m = make_box(1.0, 2.0, 3.0);
  EXPECT_EQ(m.triangle_count(), 12u);
  auto [lo, hi] = m.bounds();
  EXPECT_FLOAT_EQ(lo.x(), -0.5f);
  EXPECT_FLOAT_EQ(hi.y(), 1.0f);
  EXPECT_FLOAT_EQ(hi.z(), 1.5f);
  expect_outward(m);
}

TEST(Shapes, SphereSurfaceWithinHalfAPercent) {
  Mesh m = make_sphere(0.5);
  EXPECT_LT(max_sphere_deviation(m, 0.5), 0.005);
  EXPECT_LT(max_sphere_deviation(m, 0.5), 0.002);  // what shapes.h promises
  expect_outward(m);
  // Vertex normals are the exact radial directions.
  for (size_t i = 0; i < m.positions.size(); ++i) {
    Eigen::Vector3f n(m.normals[i].x, m.normals[i].y, m.normals[i].z);
    EXPECT_NEAR(n.dot(at(m, i).normalized()), 1.0f, 1e-5);
  }
}

TEST(Shapes, CylinderAndConeAreClosedAndOutward) {
  Mesh c = make_cylinder(0.5, 2.0, true, true, true);
  auto [lo, hi] = c.bounds();
  EXPECT_FLOAT_EQ(lo.y(), -1.0f);
  EXPECT_FLOAT_EQ(hi.y(), 1.0f);
  EXPECT_NEAR(hi.x(), 0.5f, 1e-6);
  expect_outward(c);
  EXPECT_EQ(make_cylinder(0.5, 2.0, true, false, false).triangle_count(), 2u * kCircleSegments);
  Mesh k = make_cone(0.5, 1.0, true, true);
  expect_outward(k);
  auto [klo, khi] = k.bounds();
  EXPECT_FLOAT_EQ(khi.y(), 0.5f);
  EXPECT_FLOAT_EQ(klo.y(), -0.5f);
}
