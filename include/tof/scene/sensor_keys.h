#pragma once
// The [sensor] keys as documentation: `tofsim keys` and the key table of
// docs/scene-format.md, generated from the one list the reader and meta.json use.
#include <string>

#include <nlohmann/json.hpp>

#include "tof/scene/scene_desc.h"

namespace tof {

std::string describe_sensor_keys_text();
// The Markdown table of docs/scene-format.md's [sensor] section.
std::string describe_sensor_keys_markdown();

// The plain [sensor] keys of `s` into `out` (meta.json's scene.sensor), as the list says.
void write_plain_sensor_keys(const SensorDesc& s, nlohmann::json& out);

}  // namespace tof
