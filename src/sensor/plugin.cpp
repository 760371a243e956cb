#include "tof/sensor/plugin.h"

#include <dlfcn.h>

#include <filesystem>
#include <mutex>
#include <set>
#include <stdexcept>

#include <fmt/format.h>

#include "tof/core/error.h"

namespace tof {

void load_stage_plugin(const std::string& path, const SourceLoc& where, StageRegistry& registry) {
  static std::mutex mutex;
  static std::set<std::string> loaded;
  std::lock_guard lock(mutex);
  std::error_code ec;
  const std::string canonical = std::filesystem::weakly_canonical(path, ec).string();
  if (loaded.count(canonical)) return;
  if (!std::filesystem::exists(canonical, ec)) throw InputError(where, fmt::format("plugin '{}': no such file", path));
  // The handle is kept for the life of the process: its stages live in the registry.
  void* handle = dlopen(canonical.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) throw InputError(where, fmt::format("plugin '{}' cannot be loaded: {}", path, dlerror()));
  // The interface it was built for, before calling into it: a plugin compiled against other
  // headers would register stages whose layout this program does not share.
  using Version = int (*)();
  auto version = reinterpret_cast<Version>(dlsym(handle, "tofsim_plugin_abi_version"));
  if (!version)
    throw InputError(where, fmt::format("plugin '{}' does not say which plugin interface it was built for (it "
                                        "exports no tofsim_plugin_abi_version: put TOFSIM_PLUGIN_ABI once in its "
                                        "source and rebuild it against this tofsim's headers, interface {})",
                                        path, TOFSIM_PLUGIN_ABI_VERSION));
  if (const int built_for = version(); built_for != TOFSIM_PLUGIN_ABI_VERSION)
    throw InputError(where, fmt::format("plugin '{}' was built for plugin interface {}, this tofsim has {}: rebuild "
                                        "it against this tofsim's headers",
                                        path, built_for, TOFSIM_PLUGIN_ABI_VERSION));
  using Entry = void (*)(StageRegistry&);
  auto entry = reinterpret_cast<Entry>(dlsym(handle, "tofsim_register_stages"));
  if (!entry)
    throw InputError(where,
                     fmt::format("plugin '{}' does not export tofsim_register_stages(tof::StageRegistry&)", path));
  try {
    entry(registry);
  } catch (const std::logic_error& e) {  // a stage name that is taken: a built-in's, another plugin's
    throw InputError(where, fmt::format("plugin '{}': {}", path, e.what()));
  }
  loaded.insert(canonical);
}

}  // namespace tof
