#include "editor_panel.h"

#include <algorithm>

#include <imgui.h>
#include <imgui_stdlib.h>

#include <Eigen/Geometry>
#include <fmt/format.h>

#include "tof/core/error.h"
#include "tof/io/meta.h"
#include "tof/scene/scene_keys.h"
#include "tof/sensor/pipeline.h"
#include "tof/sensor/registry.h"

namespace tof {
namespace {

AxisAngle to_axis_angle(const Eigen::Quaterniond& q) {
  const Eigen::AngleAxisd aa(q);
  AxisAngle out;
  if (std::fabs(aa.angle()) > 1e-12) out.axis = {aa.axis().x(), aa.axis().y(), aa.axis().z()};
  out.angle_deg = aa.angle() * 180.0 / M_PI;
  return out;
}

std::string toml_of_json(const nlohmann::json& j) {
  if (j.is_string()) return j.get<std::string>();  // a bare word is taken as a string
  return j.dump();                                 // numbers, booleans and arrays read the same in TOML
}

}  // namespace

namespace {

// "sensor.full_well_e [e-], > 0, default 1e6: a tap at or above this saturates": the key's
// documentation from its table's key list, when it has one.
std::string key_help(const std::string& path) {
  const auto dot = path.find('.');
  if (dot == std::string::npos) return path;
  const auto doc = describe_key(path.substr(0, dot), path.substr(dot + 1));
  if (!doc) return path;
  return fmt::format("{}{}, {}, default {}: {}", path, doc->unit == "–" ? "" : " [" + doc->unit + "]", doc->range_text,
                     doc->default_text, doc->meaning);
}

// The hovered item's tooltip: `text`, wrapped.
void wrapped_tooltip(const std::string& text) {
  if (!ImGui::IsItemHovered()) return;
  ImGui::BeginTooltip();
  ImGui::PushTextWrapPos(ImGui::GetFontSize() * 35.0f);
  ImGui::TextUnformatted(text.c_str());
  ImGui::PopTextWrapPos();
  ImGui::EndTooltip();
}

}  // namespace

bool EditorPanel::text_field(const std::string& label, const std::string& key, const std::string& current,
                             SceneEdits& edits) {
  auto [it, inserted] = text_.try_emplace(key, current);
  ImGui::SetNextItemWidth(-170);
  const bool enter = ImGui::InputText(label.c_str(), &it->second, ImGuiInputTextFlags_EnterReturnsTrue);
  wrapped_tooltip(key_help(key) + "\n(a TOML value; Enter applies)");
  if (!enter || it->second == current) return false;
  edits.set(key, it->second);
  return true;
}

bool EditorPanel::sensor_and_sampling(const Simulator& sim, SceneEdits& edits) {
  bool changed = false;
  const nlohmann::json scene = scene_to_json(sim.desc());
  for (const char* section : {"sensor", "sampling"}) {
    if (!ImGui::CollapsingHeader(section, ImGuiTreeNodeFlags_DefaultOpen)) continue;
    ImGui::PushID(section);
    const std::vector<std::string>& moot = sim.desc().unused_by_schedule;
    for (const auto& [key, value] : scene[section].items()) {
      const std::string path = std::string(section) + "." + key;
      if (std::find(moot.begin(), moot.end(), path) != moot.end()) {  // the schedule decides it
        ImGui::TextDisabled("%s: set by the schedule ([[exposure]])", key.c_str());
        continue;
      }
      if (value.is_boolean()) {
        bool b = value.get<bool>();
        if (ImGui::Checkbox(key.c_str(), &b)) {
          edits.set(path, b ? "true" : "false");
          changed = true;
        }
        wrapped_tooltip(key_help(path));
        continue;
      }
      changed |= text_field(key, path, toml_of_json(value), edits);
    }
    // Light transport's keys, also where the scene leaves them at their defaults (meta.json
    // lists them only when used).
    if (std::string(section) == "sampling" && !scene[section].contains("bounces")) {
      changed |= text_field("bounces", "sampling.bounces", std::to_string(sim.desc().sampling.bounces), edits);
      changed |= text_field("indirect_samples", "sampling.indirect_samples",
                            std::to_string(indirect_samples_used(sim.desc().sampling)), edits);
    }
    ImGui::PopID();
  }
  return changed;
}

bool EditorPanel::stages(const Simulator& sim, SceneEdits& edits) {
  if (!ImGui::CollapsingHeader("pipeline", ImGuiTreeNodeFlags_DefaultOpen)) return false;
  bool changed = false;
  const SceneDesc& d = sim.desc();
  std::map<std::string, int> seen;  // the n-th stage of a name is configured by the n-th table of that name
  for (const std::string& name : sim.pipeline().names()) {
    const int occurrence = seen[name]++;
    const StageInfo* info = StageRegistry::global().find(name);
    int table = -1;
    for (int i = 0, n = 0; i < int(d.pipeline.size()); ++i)
      if (d.pipeline[size_t(i)].stage == name && n++ == occurrence) table = i;
    ImGui::PushID(fmt::format("{}#{}", name, occurrence).c_str());
    ImGui::TextColored(ImVec4(0.6f, 0.8f, 1.0f, 1.0f), "%s", name.c_str());
    if (info)
      for (const StageParameter& p : info->parameters) {
        double value = p.default_value;
        if (auto it = d.parameters.find(p.name); it != d.parameters.end() && std::holds_alternative<double>(it->second))
          value = std::get<double>(it->second);
        if (table >= 0)
          if (auto it = d.pipeline[size_t(table)].values.find(p.name);
              it != d.pipeline[size_t(table)].values.end() && std::holds_alternative<double>(it->second))
            value = std::get<double>(it->second);
        // A stage without its own table takes [parameters]: the edit goes there.
        const std::string key = table >= 0 ? fmt::format("pipeline.{}.{}", table, p.name) : "parameters." + p.name;
        changed |= text_field(p.unit.empty() ? p.name : fmt::format("{} ({})", p.name, p.unit), key, toml_number(value),
                              edits);
      }
    ImGui::PopID();
  }
  return changed;
}

bool EditorPanel::objects(const Simulator& sim, double time_s, SceneEdits& edits) {
  if (!ImGui::CollapsingHeader("objects", ImGuiTreeNodeFlags_DefaultOpen)) return false;
  const SceneDesc& d = sim.desc();
  if (d.objects.empty()) return false;
  selected_object_ = std::clamp(selected_object_, 0, int(d.objects.size()) - 1);
  if (ImGui::BeginCombo("object", d.objects[size_t(selected_object_)].name.c_str())) {
    for (int i = 0; i < int(d.objects.size()); ++i)
      if (ImGui::Selectable(d.objects[size_t(i)].name.c_str(), i == selected_object_)) selected_object_ = i;
    ImGui::EndCombo();
  }
  const int i = selected_object_;
  const ObjectDesc& o = d.objects[size_t(i)];
  bool changed = false;
  bool override_reflectivity = o.nir_reflectivity.has_value();
  float reflectivity = float(o.nir_reflectivity.value_or(0.5));
  if (ImGui::Checkbox("own reflectivity", &override_reflectivity) && override_reflectivity) {
    edits.set(fmt::format("object.{}.nir_reflectivity", i), toml_number(reflectivity));
    changed = true;
  }
  if (override_reflectivity) {
    ImGui::SameLine();
    ImGui::SetNextItemWidth(-1);
    if (ImGui::SliderFloat("##reflectivity", &reflectivity, 0.0f, 1.0f, "nir %.3f")) {
      edits.set(fmt::format("object.{}.nir_reflectivity", i), toml_number(reflectivity));
      changed = true;
    }
  }
  // The pose shown is the object's at the current time; editing it moves the static pose, or
  // for an animated object its keyframe at this time.
  const Pose pose = sim.scene().objects[size_t(i)].track.at(time_s);
  float position[3] = {float(pose.position.x()), float(pose.position.y()), float(pose.position.z())};
  const AxisAngle aa = to_axis_angle(pose.orientation);
  float axis[3] = {float(aa.axis[0]), float(aa.axis[1]), float(aa.axis[2])}, angle = float(aa.angle_deg);
  const bool moved = ImGui::DragFloat3("position (m)", position, 0.01f);
  const bool turned_axis = ImGui::DragFloat3("axis", axis, 0.01f, -1.0f, 1.0f);
  const bool turned = ImGui::DragFloat("angle (deg)", &angle, 0.5f);
  const bool add_key = ImGui::Button("add keyframe here");
  if (ImGui::IsItemHovered()) ImGui::SetTooltip("a key at t = %.4f s with this pose", time_s);
  if (moved || turned_axis || turned || add_key) {
    const Vec3d p = {position[0], position[1], position[2]};
    AxisAngle r{{axis[0], axis[1], axis[2]}, angle};
    if (std::fabs(r.axis[0]) + std::fabs(r.axis[1]) + std::fabs(r.axis[2]) < 1e-9) r.axis = {0, 1, 0};
    if (o.keys.empty() && !add_key) {
      edits.set(fmt::format("object.{}.position", i), toml_vector(p));
      edits.set(fmt::format("object.{}.orientation", i), toml_axis_angle(r));
    } else {
      PoseKey key;
      key.time_s = time_s;
      key.position = p;
      key.orientation = r;
      edits.set(fmt::format("object.{}.keys", i), toml_keys_with(o.keys, key));
    }
    changed = true;
  }
  return changed;
}

bool EditorPanel::camera(const Simulator& sim, double time_s, SceneEdits& edits) {
  if (!ImGui::CollapsingHeader("camera", ImGuiTreeNodeFlags_DefaultOpen)) return false;
  const CameraDesc& c = sim.desc().camera;
  const Pose pose = sim.camera_pose(time_s);
  float position[3] = {float(pose.position.x()), float(pose.position.y()), float(pose.position.z())};
  // Shown as the point 1 m ahead along the optical axis (the rig looks down -z).
  const Eigen::Vector3d ahead = pose.position + pose.orientation * Eigen::Vector3d(0, 0, -1);
  float look[3] = {float(ahead.x()), float(ahead.y()), float(ahead.z())};
  const bool moved = ImGui::DragFloat3("camera position (m)", position, 0.01f);
  const bool turned = !c.orientation && ImGui::DragFloat3("look at (m)", look, 0.01f);
  const bool add_key = ImGui::Button("add camera keyframe here");
  if (!(moved || turned || add_key)) return false;
  const Vec3d p = {position[0], position[1], position[2]}, l = {look[0], look[1], look[2]};
  if (c.keys.empty() && !add_key) {
    edits.set("camera.position", toml_vector(p));
    if (!c.orientation) edits.set("camera.look_at", toml_vector(l));
  } else {
    PoseKey key;
    key.time_s = time_s;
    key.position = p;
    if (!c.orientation) key.look_at = l;
    edits.set("camera.keys", toml_keys_with(c.keys, key));
  }
  return true;
}

void EditorPanel::save(SceneEdits& edits) {
  if (!ImGui::CollapsingHeader("save", ImGuiTreeNodeFlags_DefaultOpen)) return;
  if (save_path_.empty()) {
    const std::string& p = edits.scene_path();
    const auto dot = p.rfind(".toml");
    save_path_ = (dot == std::string::npos ? p : p.substr(0, dot)) + "_edited.toml";
  }
  ImGui::SetNextItemWidth(-60);
  ImGui::InputText("##save", &save_path_);
  ImGui::SameLine();
  if (ImGui::Button("save")) {
    try {
      edits.save(save_path_);
      save_status_ = "saved " + save_path_ + " (tofsim render reads it)";
    } catch (const std::exception& e) {
      save_status_ = std::string("not saved: ") + e.what();
    }
  }
  if (!save_status_.empty()) ImGui::TextWrapped("%s", save_status_.c_str());
}

bool EditorPanel::draw(const Simulator& sim, uint64_t state_version, double time_s, SceneEdits& edits) {
  if (state_version != version_) {
    text_.clear();  // show the new state's values
    version_ = state_version;
  }
  bool changed = false;
  changed |= sensor_and_sampling(sim, edits);
  changed |= stages(sim, edits);
  changed |= objects(sim, time_s, edits);
  changed |= camera(sim, time_s, edits);
  save(edits);
  return changed;
}

}  // namespace tof
