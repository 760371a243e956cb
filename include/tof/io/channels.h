#pragma once
// The output channels of CONTRACT.md section 4: names, types, units, meanings. One table for
// the command line (--channels), meta.json and the docs.
#include <string>
#include <vector>

#include "tof/core/frame.h"

namespace tof {

struct ChannelInfo {
  std::string name;
  DType dtype;
  int components;
  std::string unit;
  std::string meaning;
  bool produced;  // false: part of the contract, produced once the sensor simulation lands
};

// Every contract channel except the per-phase `phase_<i>`, which phase_channel() describes.
const std::vector<ChannelInfo>& channel_table();
ChannelInfo phase_channel(int index);

// The channels a frame of `phases` phase images has, in output order.
std::vector<std::string> produced_channels(int phases);

}  // namespace tof
