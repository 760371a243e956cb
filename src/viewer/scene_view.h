#pragma once
// The viewer's 3D view: the scene's meshes as wireframe, the camera with its frustum, and the
// illuminators, from an orbiting eye (drag to turn, wheel to zoom). Drawn with ImGui's draw
// list, so it needs nothing of OpenGL beyond what ImGui uses.
#include <Eigen/Core>

#include "tof/simulator.h"

namespace tof {

class SceneView {
 public:
  // Draws into a child region of `size` at the cursor, the scene posed at `time_s`.
  void draw(const Simulator& sim, double time_s, float width_px, float height_px);

 private:
  bool framed_ = false;
  Eigen::Vector3d target_ = Eigen::Vector3d::Zero();
  double yaw_ = 0.6, pitch_ = 0.4, distance_ = 5.0;
};

}  // namespace tof
