#include "tof/sensor/python_stages.h"

#include <mutex>
#include <regex>

#include <fmt/format.h>

#include "tof/core/error.h"

namespace tof {
namespace {

std::mutex& loader_mutex() {
  static std::mutex mutex;
  return mutex;
}

PythonStageLoader& installed_loader() {
  static PythonStageLoader loader;
  return loader;
}

}  // namespace

void set_python_stage_loader(PythonStageLoader loader) {
  std::lock_guard lock(loader_mutex());
  installed_loader() = std::move(loader);
}

void load_python_stage(const std::string& spec, const std::string& scene_directory, const SourceLoc& where,
                       StageRegistry& registry) {
  static const std::regex form(R"(([A-Za-z_][A-Za-z0-9_]*(?:\.[A-Za-z_][A-Za-z0-9_]*)*):([A-Za-z_][A-Za-z0-9_]*))");
  std::smatch m;
  if (spec.size() > 256 || !std::regex_match(spec, m, form))  // bounded: std::regex recurses per character
    throw InputError(where, fmt::format("python = \"{}\" must name a module and one of its functions, "
                                        "\"module:function\" (e.g. \"my_stages:add_bias\")",
                                        spec));
  if (registry.find(python_stage_name(spec))) return;  // once per process: Python keeps the module
  PythonStageLoader loader;
  {
    std::lock_guard lock(loader_mutex());
    loader = installed_loader();
  }
  if (!loader)
    throw InputError(where, fmt::format("python = \"{}\": this program cannot run Python stages (tofsim render, "
                                        "tofsim view and the Python module can)",
                                        spec));
  // Called without the lock: the loader takes Python's GIL, which a caller may hold already.
  loader(m[1].str(), m[2].str(), scene_directory, where, registry);
}

}  // namespace tof
