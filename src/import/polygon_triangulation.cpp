#include "polygon_triangulation.h"

#include <cstddef>

namespace tof {

void triangulate_polygon(const std::vector<int>& polygon, const std::vector<Eigen::Vector3f>& points, bool convex,
                         std::vector<std::array<int, 3>>& out) {
  const size_t n = polygon.size();
  if (n < 3) return;
  if (convex || n == 3) {
    for (size_t i = 1; i + 1 < n; ++i) out.push_back({0, int(i), int(i + 1)});
    return;
  }
  // Newell normal, then project onto the dominant plane.
  Eigen::Vector3f normal = Eigen::Vector3f::Zero();
  for (size_t i = 0; i < n; ++i) {
    const auto& a = points[polygon[i]];
    const auto& b = points[polygon[(i + 1) % n]];
    normal += Eigen::Vector3f((a.y() - b.y()) * (a.z() + b.z()), (a.z() - b.z()) * (a.x() + b.x()),
                              (a.x() - b.x()) * (a.y() + b.y()));
  }
  int drop = 0;
  normal.cwiseAbs().maxCoeff(&drop);
  const int u = (drop + 1) % 3, v = (drop + 2) % 3;
  const float orientation = normal[drop] >= 0 ? 1.0f : -1.0f;
  auto p2 = [&](size_t k) { return Eigen::Vector2f(points[polygon[k]][u], points[polygon[k]][v]); };
  auto cross = [](Eigen::Vector2f a, Eigen::Vector2f b, Eigen::Vector2f c) {
    return (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
  };
  std::vector<int> remaining(n);
  for (size_t i = 0; i < n; ++i) remaining[i] = int(i);
  size_t guard = 0;
  while (remaining.size() > 3 && guard < n * n) {
    ++guard;
    bool clipped = false;
    for (size_t i = 0; i < remaining.size(); ++i) {
      int ia = remaining[(i + remaining.size() - 1) % remaining.size()], ib = remaining[i],
          ic = remaining[(i + 1) % remaining.size()];
      Eigen::Vector2f a = p2(ia), b = p2(ib), c = p2(ic);
      if (orientation * cross(a, b, c) <= 0) continue;  // reflex corner
      bool contains = false;
      for (int k : remaining) {
        if (k == ia || k == ib || k == ic) continue;
        Eigen::Vector2f p = p2(k);
        if (orientation * cross(a, b, p) >= 0 && orientation * cross(b, c, p) >= 0 &&
            orientation * cross(c, a, p) >= 0) {
          contains = true;
          break;
        }
      }
      if (contains) continue;
      out.push_back({ia, ib, ic});
      remaining.erase(remaining.begin() + i);
      clipped = true;
      break;
    }
    if (!clipped) break;  // degenerate or self-intersecting: fan what is left
  }
  for (size_t i = 1; i + 1 < remaining.size(); ++i) out.push_back({remaining[0], remaining[i], remaining[i + 1]});
}

}  // namespace tof
