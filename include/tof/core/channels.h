#pragma once
// The output channels of docs/output.md: names, types, units, meanings. One table for
// the command line (--channels), meta.json and the docs.
#include <optional>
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
};

// Every contract channel except the per-phase `phase_<i>`, which phase_channel() describes.
const std::vector<ChannelInfo>& channel_table();
ChannelInfo phase_channel(int index);

// Any channel tofsim knows: the table, phase_<i>, the taps tap_a_<i> / tap_b_<i> and
// saturated; nothing for another stage's output.
std::optional<ChannelInfo> describe_channel(const std::string& name);

// What render_ground_truth makes, in its order (part_id is written only when asked for).
const std::vector<std::string>& ground_truth_channels();
// The flow ground truth (flow, scene_flow): written on request, made after the pipeline (no
// stage reads them).
const std::vector<std::string>& flow_channels();

// The channel tables of docs/output.md (`tofsim channels --markdown`), and as plain text.
std::string describe_channels_markdown();
std::string describe_channels_text();

// The standard channels (docs/output.md) for `phases` phase images, in output order.
std::vector<std::string> contract_channels(int phases);

}  // namespace tof
