#pragma once
// Polygons into triangles: convex ones fanned, others ear-clipped in their own plane (VRML97
// IndexedFaceSet faces with convex FALSE, and any face of more than three corners).
#include <array>
#include <vector>

#include <Eigen/Core>

namespace tof {

// Appends the triangles of `polygon` (indices into `points`) as corner numbers into `polygon`
// (0 .. polygon.size() - 1). A degenerate or self-intersecting polygon is fanned from where
// ear clipping stops.
void triangulate_polygon(const std::vector<int>& polygon, const std::vector<Eigen::Vector3f>& points, bool convex,
                         std::vector<std::array<int, 3>>& out);

}  // namespace tof
