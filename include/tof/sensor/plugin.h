#pragma once
// C++ stage plugins: a shared library exporting
//
//   extern "C" void tofsim_register_stages(tof::StageRegistry& registry);
//
// which adds its stages with StageRegistry::add, exactly as the built-ins do. A scene loads
// one with `plugin = "path/libstage.so"` in a [[pipeline]] table (relative to the scene
// file). See examples/plugin/.
#include <string>

#include "tof/sensor/registry.h"

#define TOFSIM_PLUGIN_ENTRY tofsim_register_stages

namespace tof {

// Loads the library once per process and lets it register; throws InputError at `where`.
void load_stage_plugin(const std::string& path, const SourceLoc& where, StageRegistry& registry);

}  // namespace tof
