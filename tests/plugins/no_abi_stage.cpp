// A plugin that does not say which plugin interface it was built for (no TOFSIM_PLUGIN_ABI):
// the loader must refuse it before calling tofsim_register_stages.
#include <cstdlib>

#include "tof/sensor/plugin.h"

extern "C" void tofsim_register_stages(tof::StageRegistry&) { std::abort(); }  // never called
