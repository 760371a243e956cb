#include "tof/core/channels.h"

#include <fmt/format.h>

#include <algorithm>

namespace tof {

const std::vector<ChannelInfo>& channel_table() {
  static const std::vector<ChannelInfo> table = {
      {"intensity", DType::f32, 1, "electrons", "mean over the phase images of the tap sum A + B"},
      {"amplitude", DType::f32, 1, "electrons", "demodulated amplitude"},
      {"distance", DType::f32, 1, "m",
       "measured radial distance, wrapped into [0, c / (2 f)) (several frequencies: [0, c / (2 gcd f))); 0 where not "
       "valid"},
      {"depth", DType::f32, 1, "m", "measured z depth; 0 where not valid"},
      {"valid", DType::u8, 1, "",
       "1 where the measurement is usable (not saturated, amplitude above the demodulation stage's min_amplitude_e)"},
      {"gt_distance", DType::f32, 1, "m",
       "ideal radial distance of the pixel-centre ray at the frame's gt_time_s; 0 where nothing is hit"},
      {"gt_depth", DType::f32, 1, "m",
       "ideal z depth (OpenCV camera frame), same ray and time; 0 where nothing is hit"},
      {"gt_normal", DType::f32, 3, "",
       "unit surface normal facing the camera, OpenCV camera frame; 0 where nothing is hit"},
      {"object_id", DType::i32, 1, "", "index of the [[object]] hit (file order, from 0), -1 for none"},
      {"reflectivity", DType::f32, 1, "", "NIR reflectivity at the hit; 0 where nothing is hit"},
  };
  return table;
}

ChannelInfo phase_channel(int index) {
  return {fmt::format("phase_{}", index), DType::f32, 1, "electrons",
          fmt::format("raw phase image {}: the pixel's tap difference A - B", index)};
}

std::optional<ChannelInfo> describe_channel(const std::string& name) {
  for (const auto& c : channel_table())
    if (c.name == name) return c;
  auto index_after = [&](const std::string& prefix) -> std::optional<int> {
    if (name.rfind(prefix, 0) != 0 || name.size() == prefix.size() || name.size() > prefix.size() + 4)
      return std::nullopt;
    for (size_t i = prefix.size(); i < name.size(); ++i)
      if (name[i] < '0' || name[i] > '9') return std::nullopt;
    return std::stoi(name.substr(prefix.size()));
  };
  if (auto i = index_after("phase_")) return phase_channel(*i);
  for (const char* tap : {"a", "b"})
    if (auto i = index_after(fmt::format("tap_{}_", tap)))
      return ChannelInfo{name, DType::f32, 1, "electrons",
                         fmt::format("charge of tap {} in phase image {}", tap[0] == 'a' ? "A" : "B", *i)};
  if (name == "transient")  // (H, W, bins): the component count is the scene's transient.bins
    return ChannelInfo{name, DType::f32, 0, "electrons",
                       "the first exposure's signal electrons binned by optical path length, (H, W, transient.bins); "
                       "bin k covers [start_m + k bin_m, start_m + (k + 1) bin_m)"};
  if (name == "part_id")  // not written unless asked for (--channels), so that existing datasets keep their files
    return ChannelInfo{name, DType::i32, 1, "",
                       "the index of the model file's shape the pixel-centre ray hits (a VRML Shape, numbered in the "
                       "order the file's Shape nodes are first met, so a USEd Shape keeps its number; an Assimp mesh "
                       "in the file's order, meshes of the same material kept apart), 0 for built-in shapes, -1 for "
                       "none: instance segmentation within one object"};
  if (name == "flow")
    return ChannelInfo{name, DType::f32, 2, "px",
                       "optical flow (du, dv), u right, v down: where the surface point seen at the pixel centre at "
                       "gt_time_s projects at the next frame's gt_time_s (the last frame: gt_time_s + 1 / "
                       "frame_rate_hz), minus the pixel centre; exact for rigid motion of objects, model parts and "
                       "camera, with the lens's distortion; NaN where nothing is hit or the point is behind the "
                       "camera then"};
  if (name == "scene_flow")
    return ChannelInfo{name, DType::f32, 3, "m",
                       "scene flow: that point's position at the next time minus its position now, each in the "
                       "OpenCV camera frame of its own time; NaN where nothing is hit"};
  if (name == "saturated")
    return ChannelInfo{name, DType::u8, 1, "", "1 where a tap reached the full well (sensor.full_well_e)"};
  if (name == "distance_sigma")
    return ChannelInfo{name, DType::f32, 1, "m",
                       "the standard deviation of `distance` that the pipeline's noise model predicts for the pixel "
                       "(shot, read and quantisation noise its stages declare, also when sensor.noise = false); "
                       "several frequencies: of the unwrapped, inverse-variance weighted distance; inf where the "
                       "amplitude is 0"};
  return std::nullopt;
}

const std::vector<std::string>& ground_truth_channels() {
  static const std::vector<std::string> names = {"gt_distance", "gt_depth",     "gt_normal",
                                                 "object_id",   "reflectivity", "part_id"};
  return names;
}

const std::vector<std::string>& flow_channels() {
  static const std::vector<std::string> names = {"flow", "scene_flow"};
  return names;
}

namespace {

const char* dtype_name(DType t) { return t == DType::f32 ? "float32" : t == DType::i32 ? "int32" : "uint8"; }

// One documented channel (a pattern such as phase_<i> for the numbered ones).
struct ChannelRow {
  std::string name, type, unit, meaning;
};

ChannelRow row_of(const ChannelInfo& c, const std::string& name) {
  const std::string type = c.components > 1    ? fmt::format("{} (H, W, {})", dtype_name(c.dtype), c.components)
                           : c.components == 0 ? fmt::format("{} (H, W, bins)", dtype_name(c.dtype))
                                               : dtype_name(c.dtype);
  // The transient is binned before any stage that digitises.
  const std::string unit = c.unit == "electrons" && name != "transient" ? "electrons (DN with an `adc` stage)"
                           : c.unit.empty()                             ? "-"
                                                                        : c.unit;
  return {name, type, unit, c.meaning};
}

// The standard channels (written by default), then those written on request.
std::pair<std::vector<ChannelRow>, std::vector<ChannelRow>> channel_rows() {
  std::vector<ChannelRow> standard, on_request;
  ChannelInfo phase = phase_channel(0);
  phase.meaning = "raw phase image i: the pixel's tap difference A - B";
  standard.push_back(row_of(phase, "phase_<i>"));
  for (const ChannelInfo& c : channel_table()) standard.push_back(row_of(c, c.name));
  on_request.push_back(row_of(*describe_channel("part_id"), "part_id"));
  ChannelInfo tap = *describe_channel("tap_a_0");
  for (const char* t : {"a", "b"}) {
    tap.meaning = fmt::format("charge of tap {} in phase image i", t[0] == 'a' ? "A" : "B");
    on_request.push_back(row_of(tap, fmt::format("tap_{}_<i>", t)));
  }
  on_request.push_back(row_of(*describe_channel("saturated"), "saturated"));
  on_request.push_back(row_of(*describe_channel("distance_sigma"), "distance_sigma"));
  on_request.push_back(row_of(*describe_channel("transient"), "transient"));
  for (const std::string& name : flow_channels()) on_request.push_back(row_of(*describe_channel(name), name));
  return {standard, on_request};
}

constexpr const char* kOnRequest =
    "On request (`--channels`), or with the scene table that makes them (`transient` with `[transient]`):";

}  // namespace

std::string describe_channels_markdown() {
  const auto [standard, on_request] = channel_rows();
  auto table = [](const std::vector<ChannelRow>& rows) {
    std::string out = "| channel | dtype | unit | meaning |\n|---|---|---|---|\n";
    for (const ChannelRow& r : rows) out += fmt::format("| `{}` | {} | {} | {} |\n", r.name, r.type, r.unit, r.meaning);
    return out;
  };
  return table(standard) + "\n" + kOnRequest + "\n\n" + table(on_request);
}

std::string describe_channels_text() {
  const auto [standard, on_request] = channel_rows();
  auto list = [](const std::vector<ChannelRow>& rows) {
    std::string out;
    for (const ChannelRow& r : rows) out += fmt::format("  {} ({}, {})\n      {}\n", r.name, r.type, r.unit, r.meaning);
    return out;
  };
  return "Written by default:\n" + list(standard) + "\n" + kOnRequest + "\n" + list(on_request);
}

std::vector<std::string> contract_channels(int phases) {
  std::vector<std::string> out;
  for (int i = 0; i < phases; ++i) out.push_back(phase_channel(i).name);
  for (const auto& c : channel_table()) out.push_back(c.name);
  return out;
}

}  // namespace tof
