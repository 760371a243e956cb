#pragma once
// Typed channel ids: a channel's name, element type and component count in one constant, so
// that the stage that writes a channel and the code that reads it cannot disagree on either
// (Frame::add(channel::valid, ...) makes a uint8 channel, Frame::at(channel::valid) returns
// uint8_t*). The numbered channels of a frame's exposures (tap_a_0, tap_a_1, ...) have one id
// with the "<i>" pattern that stage declarations use.
#include <cstddef>
#include <string>
#include <string_view>

#include "tof/core/dtype.h"

namespace tof {

template <class T, int Components = 1>
struct ChannelId {
  using Element = T;
  static constexpr DType dtype = dtype_of<T>();
  static constexpr int components = Components;
  const char* name;
};

// A declared channel name that ends in "<i>" stands for one channel per exposure (phase image).
inline bool is_indexed_pattern(std::string_view name) {
  return name.size() > 3 && name.substr(name.size() - 3) == "<i>";
}
// The channel of exposure `index` that `pattern` stands for ("tap_a_<i>", 2 -> "tap_a_2").
inline std::string indexed_name(std::string_view pattern, size_t index) {
  std::string out(pattern.substr(0, pattern.size() - 3));
  out.append(std::to_string(index));
  return out;
}

// A channel per exposure: `pattern` ends in "<i>".
template <class T>
struct IndexedChannelId {
  using Element = T;
  static constexpr DType dtype = dtype_of<T>();
  static constexpr int components = 1;
  const char* pattern;

  std::string_view prefix() const {
    const std::string_view p(pattern);
    return p.substr(0, p.size() - 3);
  }
  std::string name(size_t index) const { return indexed_name(pattern, index); }
  // The index in `channel` ("tap_a_12" -> 12), -1 for another name. Up to four digits. (Not
  // std::optional: this header is part of the plugin interface, kept to few standard headers.)
  int index_of(std::string_view channel) const {
    const std::string_view p = prefix();
    if (channel.substr(0, p.size()) != p || channel.size() == p.size() || channel.size() > p.size() + 4) return -1;
    int index = 0;
    for (char c : channel.substr(p.size())) {
      if (c < '0' || c > '9') return -1;
      index = index * 10 + (c - '0');
    }
    return index;
  }
  // Whether `channel` is one of this id's channels ("tap_a_3" of tap_a).
  bool names(std::string_view channel) const { return index_of(channel) >= 0; }
};

// Every channel tofsim's own code writes or reads by name (their meanings: channels.h's table).
namespace channel {

// The sensor's raw data: per phase image.
inline constexpr IndexedChannelId<float> tap_a{"tap_a_<i>"};
inline constexpr IndexedChannelId<float> tap_b{"tap_b_<i>"};
inline constexpr IndexedChannelId<float> phase{"phase_<i>"};
inline constexpr ChannelId<uint8_t> saturated{"saturated"};
inline constexpr ChannelId<float, 0> transient{"transient"};  // (H, W, bins): the scene's transient.bins
// The part of the taps and of the transient that sampled light paths carry, apart from the
// rest when a stage reads them (the indirect filter).
inline constexpr IndexedChannelId<float> sampled_tap_a{"sampled_tap_a_<i>"};
inline constexpr IndexedChannelId<float> sampled_tap_b{"sampled_tap_b_<i>"};
inline constexpr ChannelId<float, 0> sampled_transient{"sampled_transient"};

// The demodulated measurement.
inline constexpr ChannelId<float> intensity{"intensity"};
inline constexpr ChannelId<float> amplitude{"amplitude"};
inline constexpr ChannelId<float> distance{"distance"};
inline constexpr ChannelId<float> depth{"depth"};
inline constexpr ChannelId<uint8_t> valid{"valid"};
inline constexpr ChannelId<float> distance_sigma{"distance_sigma"};

// Ground truth.
inline constexpr ChannelId<float> gt_distance{"gt_distance"};
inline constexpr ChannelId<float> gt_depth{"gt_depth"};
inline constexpr ChannelId<float, 3> gt_normal{"gt_normal"};
inline constexpr ChannelId<int32_t> object_id{"object_id"};
inline constexpr ChannelId<int32_t> part_id{"part_id"};
inline constexpr ChannelId<float> reflectivity{"reflectivity"};
inline constexpr ChannelId<float, 2> flow{"flow"};
inline constexpr ChannelId<float, 3> scene_flow{"scene_flow"};

}  // namespace channel
}  // namespace tof
