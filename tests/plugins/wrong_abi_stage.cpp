// A plugin built for another plugin interface than this tofsim's: the loader must refuse it
// before calling tofsim_register_stages (tests/sensor_test.cpp, PluginsBuiltForAnother...).
#include <cstdlib>

#include "tof/sensor/plugin.h"

extern "C" __attribute__((visibility("default"))) int tofsim_plugin_abi_version() {
  return TOFSIM_PLUGIN_ABI_VERSION + 1;
}

extern "C" void tofsim_register_stages(tof::StageRegistry&) { std::abort(); }  // never called
