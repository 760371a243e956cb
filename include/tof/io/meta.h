#pragma once
// meta.json: what a dataset's reader needs to interpret its files without the scene.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "tof/render/camera.h"
#include "tof/scene/scene_desc.h"

namespace tof {

struct RunInfo {
  uint64_t seed = 0;
  std::vector<std::string> channels;  // the channels written
  std::string phase_unit = "electrons";  // "DN" when an ADC stage ran
  std::vector<std::string> formats = {"npy"};
};

// The resolved scene with every default filled in.
nlohmann::json scene_to_json(const SceneDesc& scene);

nlohmann::json make_meta(const SceneDesc& scene, const Intrinsics& intrinsics, const RunInfo& run);

}  // namespace tof
