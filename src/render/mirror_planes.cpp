#include "mirror_planes.h"

#include <algorithm>
#include <cmath>

namespace tof {
namespace {

constexpr size_t kMaxMirrorPlanes = 64;

}  // namespace

std::vector<std::pair<Eigen::Vector3f, Eigen::Vector3f>> mirror_planes_of(const Mesh& mesh) {
  std::vector<std::pair<Eigen::Vector3f, Eigen::Vector3f>> planes;
  const auto [lo, hi] = mesh.bounds();
  const float tolerance = 1e-5f * std::max(1e-6f, (hi - lo).norm());
  for (size_t i = 0; i < mesh.triangle_count(); ++i) {
    const Eigen::Vector3f n = mesh.face_normal(i);
    if (!n.allFinite()) continue;  // degenerate
    const Vec3f& v = mesh.positions[mesh.triangles[i][0]];
    const Eigen::Vector3f p(v.x, v.y, v.z);
    bool known = false;
    for (const auto& [q, m] : planes)
      known |= std::abs(std::abs(m.dot(n)) - 1.0f) < 1e-5f && std::abs(m.dot(p - q)) < tolerance;
    if (known) continue;
    if (planes.size() == kMaxMirrorPlanes) return {};
    planes.push_back({p, n});
  }
  return planes;
}

}  // namespace tof
