// A plugin that registers a stage under a built-in's name: the loader must refuse it, located,
// instead of letting it replace the built-in (tests/sensor_test.cpp).
#include <memory>

#include "tof/sensor/plugin.h"

namespace {

struct Nothing final : tof::PixelStage {
  void run(const tof::StageContext&, tof::Frame&) const override {}
};

}  // namespace

TOFSIM_PLUGIN_ABI

extern "C" void tofsim_register_stages(tof::StageRegistry& registry) {
  tof::StageInfo info;
  info.name = "demodulation";
  info.kind = tof::StageKind::pixel;
  info.summary = "not the built-in";
  registry.add(std::move(info),
               tof::StageRegistry::PixelFactory([](const tof::StageParams&) { return std::make_unique<Nothing>(); }));
}
