#pragma once
// Stages by name. Built-ins register in one place (src/sensor/stages/registration.cpp); a
// plugin or the Python module adds its own through the same calls.
#include <memory>
#include <string>
#include <vector>

#include "tof/core/function.h"
#include "tof/core/registry.h"
#include "tof/sensor/stage.h"

namespace tof {

class StageRegistry {
 public:
  using SampleFactory = Function<std::unique_ptr<SampleStage>(const StageParams&)>;
  using PixelFactory = Function<std::unique_ptr<PixelStage>(const StageParams&)>;

  StageRegistry() : entries_("stage") {}
  // The process-wide registry, built-ins included.
  static StageRegistry& global();

  // A stage's name once (std::logic_error when it is there: a plugin cannot replace a
  // built-in); replace_pixel for a stage defined again on purpose (Python's register_stage).
  void add(StageInfo info, SampleFactory factory);
  void add(StageInfo info, PixelFactory factory);
  void replace_pixel(StageInfo info, PixelFactory factory);

  const StageInfo* find(const std::string& name) const;
  std::vector<const StageInfo*> all() const;  // sorted by name
  std::unique_ptr<SampleStage> make_sample(const std::string& name, const StageParams& params) const;
  std::unique_ptr<PixelStage> make_pixel(const std::string& name, const StageParams& params) const;

 private:
  struct Entry {
    StageInfo info;
    SampleFactory sample;
    PixelFactory pixel;
  };
  Registry<Entry> entries_;
};

void register_builtin_stages(StageRegistry& registry);

// The reference text of every stage (what `tofsim stages` prints and docs/stages.md holds).
std::string describe_stages(const StageRegistry& registry, bool markdown);

}  // namespace tof
