#pragma once
// The planes a mirror's triangles lie in, for image sources (path_tracer.h). Private to src/render.
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "tof/import/mesh.h"

namespace tof {

// (point, unit normal) per plane in the mesh's object space: at most 64 of them (a flat
// mirror, a box); a curved mirror has none (docs/physics.md says what that leaves out).
std::vector<std::pair<Eigen::Vector3f, Eigen::Vector3f>> mirror_planes_of(const Mesh& mesh);

}  // namespace tof
