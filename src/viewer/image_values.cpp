#include "image_values.h"

#include <algorithm>
#include <cmath>

#include "tof/core/channels.h"
#include "tof/viewer/viewer.h"
#include "tof/core/channel_id.h"

namespace tof {

std::vector<std::string> viewable_images(const std::vector<std::string>& channels) {
  std::vector<std::string> out = channels;
  auto has = [&](const char* n) { return std::find(channels.begin(), channels.end(), n) != channels.end(); };
  if (has(channel::distance.name) && has(channel::gt_distance.name) && has(channel::valid.name))
    out.push_back("distance_error");
  if (has(channel::depth.name) && has(channel::gt_depth.name) && has(channel::valid.name)) out.push_back("depth_error");
  return out;
}

std::vector<std::string> viewable_images(const Frame& frame) {
  std::vector<std::string> channels;
  for (const auto& [name, channel] : frame.channels) channels.push_back(name);
  return viewable_images(channels);
}

namespace {

bool is_error_image(const std::string& name) { return name == "distance_error" || name == "depth_error"; }

}  // namespace

std::string source_channel(const std::string& image) {
  return is_error_image(image) ? image.substr(0, image.find('_')) : image;
}

ImageValues image_values(const Frame& frame, const std::string& name) {
  ImageValues v;
  const std::string base = source_channel(name);
  auto it = frame.channels.find(base);
  if (it == frame.channels.end()) return v;
  const Channel& c = it->second;
  v.width = c.width, v.height = c.height, v.components = c.components;
  v.values.resize(c.element_count());
  for (size_t i = 0; i < v.values.size(); ++i)
    v.values[i] = c.dtype == DType::f32   ? c.data<float>()[i]
                  : c.dtype == DType::i32 ? float(c.data<int32_t>()[i])
                                          : float(c.data<uint8_t>()[i]);
  if (auto info = describe_channel(base)) v.unit = info->unit;
  if (is_error_image(name)) {
    const float* truth = frame.channels.at("gt_" + base).data<float>();
    const uint8_t* valid = frame.at(channel::valid);
    for (size_t i = 0; i < v.values.size(); ++i) v.values[i] = valid[i] && truth[i] > 0 ? v.values[i] - truth[i] : NAN;
  }
  return v;
}

}  // namespace tof
