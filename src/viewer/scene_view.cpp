#include "scene_view.h"

#include <imgui.h>

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

namespace tof {
namespace {

// At most this many triangles are drawn (evenly subsampled): the view stays interactive for
// million-triangle models.
constexpr size_t kMaxTriangles = 20000;

}  // namespace

void SceneView::draw(const Simulator& sim, double time_s, float width_px, float height_px) {
  ImGui::BeginChild("scene3d", ImVec2(width_px, height_px), true, ImGuiWindowFlags_NoMove);
  const ImVec2 p0 = ImGui::GetCursorScreenPos();
  const ImVec2 size = ImGui::GetContentRegionAvail();
  ImGui::InvisibleButton("orbit", ImVec2(std::max(1.0f, size.x), std::max(1.0f, size.y)));
  ImDrawList* draw = ImGui::GetWindowDrawList();
  draw->AddRectFilled(p0, ImVec2(p0.x + size.x, p0.y + size.y), IM_COL32(24, 26, 30, 255));

  // World-space geometry of this time.
  const Scene& scene = sim.scene();
  struct Part {
    const Mesh* mesh;
    Eigen::Affine3d to_world;
  };
  std::vector<Part> parts;
  Eigen::AlignedBox3d box;
  size_t triangles = 0;
  for (const SceneObject& object : scene.objects) {
    const Eigen::Affine3d object_to_world = object.track.at(time_s).matrix();
    parts.push_back({&object.model->static_mesh, object_to_world});
    if (object.model->animation) {
      const auto frames = object.model->animation->part_frames(time_s);
      for (size_t i = 0; i < object.model->parts.size(); ++i)
        parts.push_back({&object.model->parts[i], object_to_world * frames[i]});
    }
  }
  for (const Part& p : parts) {
    triangles += p.mesh->triangles.size();
    const size_t step = std::max<size_t>(1, p.mesh->positions.size() / 2000);
    for (size_t i = 0; i < p.mesh->positions.size(); i += step) {
      const Vec3f& v = p.mesh->positions[i];
      box.extend(p.to_world * Eigen::Vector3d(v.x, v.y, v.z));
    }
  }
  const Pose camera = sim.camera_pose(time_s);
  box.extend(camera.position);
  const std::vector<LightPlacement> lights = sim.lights_at(time_s);
  for (const LightPlacement& l : lights) box.extend(l.position_world);
  // Framing: the sphere around the box fits the narrower of the view's two angles.
  const double half_fov_y = 25.0 * M_PI / 180.0;
  const double half_fov_x = std::atan(std::tan(half_fov_y) * size.x / std::max(1.0f, size.y));
  if (!framed_ && !box.isEmpty()) {
    target_ = box.center();
    const double radius = std::max(0.05, 0.5 * box.diagonal().norm());
    distance_ = 1.05 * radius / std::sin(std::min(half_fov_x, half_fov_y));
    framed_ = true;
  }
  if (ImGui::IsItemActive() && ImGui::IsMouseDragging(ImGuiMouseButton_Left)) {
    const ImVec2 d = ImGui::GetIO().MouseDelta;
    yaw_ -= d.x * 0.01;
    pitch_ = std::clamp(pitch_ + d.y * 0.01, -1.5, 1.5);
  }
  if (ImGui::IsItemHovered() && ImGui::IsMouseDoubleClicked(ImGuiMouseButton_Left)) framed_ = false;  // next draw
  if (ImGui::IsItemHovered() && ImGui::GetIO().MouseWheel != 0)
    distance_ *= std::pow(0.9, double(ImGui::GetIO().MouseWheel));

  // Eye on a sphere around the target, y up; perspective 50 degrees.
  const Eigen::Vector3d eye = target_ + distance_ * Eigen::Vector3d(std::cos(pitch_) * std::sin(yaw_), std::sin(pitch_),
                                                                    std::cos(pitch_) * std::cos(yaw_));
  const Eigen::Vector3d forward = (target_ - eye).normalized();
  const Eigen::Vector3d right = forward.cross(Eigen::Vector3d::UnitY()).normalized();
  const Eigen::Vector3d up = right.cross(forward);
  const double focal = 0.5 * size.y / std::tan(25.0 * M_PI / 180.0);
  auto project = [&](const Eigen::Vector3d& w, ImVec2& out) {
    const Eigen::Vector3d d = w - eye;
    const double z = d.dot(forward);
    if (z < 1e-3) return false;
    out = ImVec2(float(p0.x + size.x / 2 + focal * d.dot(right) / z), float(p0.y + size.y / 2 - focal * d.dot(up) / z));
    return true;
  };
  auto line = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b, ImU32 colour, float thickness = 1.0f) {
    ImVec2 pa, pb;
    if (project(a, pa) && project(b, pb)) draw->AddLine(pa, pb, colour, thickness);
  };

  draw->PushClipRect(p0, ImVec2(p0.x + size.x, p0.y + size.y), true);
  const size_t stride = std::max<size_t>(1, triangles / kMaxTriangles);
  for (const Part& p : parts) {
    const auto& pos = p.mesh->positions;
    for (size_t t = 0; t < p.mesh->triangles.size(); t += stride) {
      const auto& tri = p.mesh->triangles[t];
      Eigen::Vector3d v[3];
      for (int k = 0; k < 3; ++k) v[k] = p.to_world * Eigen::Vector3d(pos[tri[k]].x, pos[tri[k]].y, pos[tri[k]].z);
      for (int k = 0; k < 3; ++k) line(v[k], v[(k + 1) % 3], IM_COL32(150, 160, 175, 110));
    }
  }
  // The camera: its frustum to 0.15 of the scene's size, through the image corners.
  const Intrinsics& k = sim.intrinsics();
  const double reach = 0.15 * std::max(1.0, box.isEmpty() ? 1.0 : box.diagonal().norm());
  const Eigen::Matrix3d rig_to_world = camera.orientation.toRotationMatrix();
  Eigen::Vector3d corners[4];
  const double us[4] = {-0.5, k.width - 0.5, k.width - 0.5, -0.5}, vs[4] = {-0.5, -0.5, k.height - 0.5, k.height - 0.5};
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector2d xy = sim.lens().undistort(us[i], vs[i]);
    // OpenCV (x right, y down, z forward) to the rig frame (x right, y up, -z forward).
    corners[i] = camera.position + rig_to_world * (Eigen::Vector3d(xy.x(), -xy.y(), -1.0) * reach);
  }
  const ImU32 camera_colour = IM_COL32(90, 200, 255, 255);
  for (int i = 0; i < 4; ++i) {
    line(camera.position, corners[i], camera_colour, 1.5f);
    line(corners[i], corners[(i + 1) % 4], camera_colour, 1.5f);
  }
  // The illuminators.
  for (const LightPlacement& l : lights) {
    ImVec2 at;
    if (project(l.position_world, at)) {
      draw->AddCircleFilled(at, 5.0f, IM_COL32(255, 210, 60, 255));
      draw->AddCircle(at, 9.0f, IM_COL32(255, 210, 60, 160));
    }
  }
  // The legend, wrapped to the pane's width over a dark band so that it is never cut off.
  const char* legend =
      "3D view: drag to turn, wheel to zoom, double-click to frame the scene; camera blue, "
      "illuminators yellow";
  const float wrap = std::max(40.0f, size.x - 12);
  const ImVec2 text = ImGui::CalcTextSize(legend, nullptr, false, wrap);
  draw->AddRectFilled(p0, ImVec2(p0.x + size.x, p0.y + text.y + 8), IM_COL32(24, 26, 30, 220));
  draw->AddText(ImGui::GetFont(), ImGui::GetFontSize(), ImVec2(p0.x + 6, p0.y + 4), IM_COL32(200, 200, 200, 255),
                legend, nullptr, wrap);
  draw->PopClipRect();
  ImGui::EndChild();
}

}  // namespace tof
