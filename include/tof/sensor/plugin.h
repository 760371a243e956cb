#pragma once
// C++ stage plugins: a shared library exporting
//
//   extern "C" void tofsim_register_stages(tof::StageRegistry& registry);
//
// which adds its stages with StageRegistry::add, exactly as the built-ins do, and, once in
// one of its files, TOFSIM_PLUGIN_ABI (the plugin interface it was compiled against). A scene
// loads one with `plugin = "path/libstage.so"` in a [[pipeline]] table (relative to the scene
// file). See examples/plugin/.
#include <string>

#include "tof/sensor/registry.h"

#define TOFSIM_PLUGIN_ENTRY tofsim_register_stages

// The plugin interface's version: this header, tof/sensor/stage.h and registry.h, and what
// they hand a stage (Frame, StageContext, StageParams, SampleBuffer, Lens, FrameTiming,
// SceneDesc). Raised with any change to them that a compiled plugin would not survive; the
// loader refuses a plugin built for another one with a clear error instead of crashing.
#define TOFSIM_PLUGIN_ABI_VERSION \
  3  // 3: StageContext::sampled_paths, TapSums::sampled_*; 2: tof::NameMap and tof::Function

// Put once in a plugin: exports the version it was compiled against.
#define TOFSIM_PLUGIN_ABI                                                             \
  extern "C" __attribute__((visibility("default"))) int tofsim_plugin_abi_version() { \
    return TOFSIM_PLUGIN_ABI_VERSION;                                                 \
  }

namespace tof {

// Loads the library once per process and lets it register; throws InputError at `where`.
void load_stage_plugin(const std::string& path, const SourceLoc& where, StageRegistry& registry);

}  // namespace tof
