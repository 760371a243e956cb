#include "tof/core/channels.h"

#include <fmt/format.h>

#include <algorithm>

#include "tof/core/channel_id.h"

namespace tof {
namespace {

template <class Id>
ChannelInfo info(Id id, std::string unit, std::string meaning) {
  return {id.name, id.dtype, id.components, std::move(unit), std::move(meaning)};
}

}  // namespace

const std::vector<ChannelInfo>& channel_table() {
  static const std::vector<ChannelInfo> table = {
      info(channel::intensity, "electrons", "mean over the phase images of the tap sum A + B"),
      info(channel::amplitude, "electrons", "demodulated amplitude"),
      info(channel::distance, "m",
           "measured radial distance, wrapped into [0, c / (2 f)) (several frequencies: [0, c / (2 gcd f))); 0 where "
           "not "
           "valid"),
      info(channel::depth, "m", "measured z depth; 0 where not valid"),
      info(channel::valid, "",
           "1 where the measurement is usable (not saturated, amplitude above the demodulation stage's "
           "min_amplitude_e)"),
      info(channel::gt_distance, "m",
           "ideal radial distance of the pixel-centre ray at the frame's gt_time_s; 0 where nothing is hit"),
      info(channel::gt_depth, "m", "ideal z depth (OpenCV camera frame), same ray and time; 0 where nothing is hit"),
      info(channel::gt_normal, "",
           "unit surface normal facing the camera, OpenCV camera frame; 0 where nothing is hit"),
      info(channel::object_id, "", "index of the [[object]] hit (file order, from 0), -1 for none"),
      info(channel::reflectivity, "", "NIR reflectivity at the hit; 0 where nothing is hit"),
  };
  return table;
}

ChannelInfo phase_channel(int index) {
  return {channel::phase.name(index), channel::phase.dtype, 1, "electrons",
          fmt::format("raw phase image {}: the pixel's tap difference A - B", index)};
}

namespace {

// The channels written on request (besides the taps), each described once.
const std::vector<ChannelInfo>& on_request_table() {
  static const std::vector<ChannelInfo> table = {
      // (H, W, bins): the component count is the scene's transient.bins.
      info(channel::transient, "electrons",
           "the first exposure's signal electrons binned by optical path length, (H, W, transient.bins); "
           "bin k covers [start_m + k bin_m, start_m + (k + 1) bin_m)"),
      info(channel::sampled_transient, "electrons",
           "the part of the transient that sampled light paths carry, before the indirect filter adds it "
           "(filtered) to `transient`; with the indirect_filter stage"),
      // Not written unless asked for (--channels), so that existing datasets keep their files.
      info(channel::part_id, "",
           "the index of the model file's shape the pixel-centre ray hits (a VRML Shape, numbered in the "
           "order the file's Shape nodes are first met, so a USEd Shape keeps its number; an Assimp mesh "
           "in the file's order, meshes of the same material kept apart), 0 for built-in shapes, -1 for "
           "none: instance segmentation within one object"),
      info(channel::flow, "px",
           "optical flow (du, dv), u right, v down: where the surface point seen at the pixel centre at "
           "gt_time_s projects at the next frame's gt_time_s (the last frame: gt_time_s + 1 / "
           "frame_rate_hz), minus the pixel centre; exact for rigid motion of objects, model parts and "
           "camera, with the lens's distortion; NaN where nothing is hit or the point is behind the "
           "camera then"),
      info(channel::scene_flow, "m",
           "scene flow: that point's position at the next time minus its position now, each in the "
           "OpenCV camera frame of its own time; NaN where nothing is hit"),
      info(channel::saturated, "", "1 where a tap reached the full well (sensor.full_well_e)"),
      info(channel::distance_sigma, "m",
           "the standard deviation of `distance` that the pipeline's noise model predicts for the pixel "
           "(shot, read and quantisation noise its stages declare, also when sensor.noise = false); "
           "several frequencies: of the unwrapped, inverse-variance weighted distance; inf where the "
           "amplitude is 0"),
  };
  return table;
}

}  // namespace

namespace {

// What sampled_tap_a_<i> and sampled_tap_b_<i> hold, for phase image `image`.
std::string sampled_tap_meaning(const char* letter, const std::string& image) {
  return fmt::format(
      "the part of tap {} in phase image {} that sampled light paths carry, before the indirect filter adds it "
      "(filtered) to the tap; with the indirect_filter stage",
      letter, image);
}

}  // namespace

std::optional<ChannelInfo> describe_channel(const std::string& name) {
  for (const auto& c : channel_table())
    if (c.name == name) return c;
  if (const int i = channel::phase.index_of(name); i >= 0) return phase_channel(i);
  for (const auto& [tap, letter] : {std::pair{channel::tap_a, "A"}, std::pair{channel::tap_b, "B"}})
    if (const int i = tap.index_of(name); i >= 0)
      return ChannelInfo{name, tap.dtype, 1, "electrons", fmt::format("charge of tap {} in phase image {}", letter, i)};
  for (const auto& [tap, letter] : {std::pair{channel::sampled_tap_a, "A"}, std::pair{channel::sampled_tap_b, "B"}})
    if (const int i = tap.index_of(name); i >= 0)
      return ChannelInfo{name, tap.dtype, 1, "electrons", sampled_tap_meaning(letter, std::to_string(i))};
  for (const auto& c : on_request_table())
    if (c.name == name) return c;
  return std::nullopt;
}

const std::vector<std::string>& ground_truth_channels() {
  static const std::vector<std::string> names = {channel::gt_distance.name,  channel::gt_depth.name,
                                                 channel::gt_normal.name,    channel::object_id.name,
                                                 channel::reflectivity.name, channel::part_id.name};
  return names;
}

const std::vector<std::string>& flow_channels() {
  static const std::vector<std::string> names = {channel::flow.name, channel::scene_flow.name};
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
  // The transient and the sampled light are gathered before any stage that digitises.
  const std::string unit = c.unit == "electrons" && name != channel::transient.name && name.rfind("sampled_", 0) != 0
                               ? "electrons (DN with an `adc` stage)"
                           : c.unit.empty() ? "-"
                                            : c.unit;
  return {name, type, unit, c.meaning};
}

// The standard channels (written by default), then those written on request.
std::pair<std::vector<ChannelRow>, std::vector<ChannelRow>> channel_rows() {
  std::vector<ChannelRow> standard, on_request;
  ChannelInfo phase = phase_channel(0);
  phase.meaning = "raw phase image i: the pixel's tap difference A - B";
  standard.push_back(row_of(phase, channel::phase.pattern));
  for (const ChannelInfo& c : channel_table()) standard.push_back(row_of(c, c.name));
  auto described = [](const char* name) { return row_of(*describe_channel(name), name); };
  on_request.push_back(described(channel::part_id.name));
  for (const auto& [tap, letter] : {std::pair{channel::tap_a, "A"}, std::pair{channel::tap_b, "B"}}) {
    ChannelInfo tap_info = *describe_channel(tap.name(0));
    tap_info.meaning = fmt::format("charge of tap {} in phase image i", letter);
    on_request.push_back(row_of(tap_info, tap.pattern));
  }
  for (const auto& [tap, letter] : {std::pair{channel::sampled_tap_a, "A"}, std::pair{channel::sampled_tap_b, "B"}}) {
    ChannelInfo tap_info = *describe_channel(tap.name(0));
    tap_info.meaning = sampled_tap_meaning(letter, "i");
    on_request.push_back(row_of(tap_info, tap.pattern));
  }
  on_request.push_back(described(channel::sampled_transient.name));
  on_request.push_back(described(channel::saturated.name));
  on_request.push_back(described(channel::distance_sigma.name));
  on_request.push_back(described(channel::transient.name));
  for (const std::string& name : flow_channels()) on_request.push_back(described(name.c_str()));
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
