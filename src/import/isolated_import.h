#pragma once
// Third-party importers (Assimp, Coin3D) read files in a child process, so that a crash,
// an abort or a hang on a malformed file becomes an InputError naming the file, and never
// takes tofsim (or a Python session, or a Dask worker) down. The child has a time and a
// memory limit and streams the meshes back through a pipe (model_serialization.h), read
// straight into their arrays while it writes.
//
// Limits, from the environment (documented in docs/scene-format.md):
//   TOFSIM_IMPORT_TIMEOUT_S    wall-clock seconds one model file may take (default 600)
//   TOFSIM_IMPORT_MEMORY_MB    memory the importer may add to the process (default: 3/4 of RAM)
//   TOFSIM_IMPORT_ISOLATION=0  read in-process instead (debuggers; nothing is guarded then)
#include <functional>
#include <string>

#include "tof/import/model_loader.h"

namespace tof {

struct ImportLimits {
  double timeout_s = 600;
  double memory_mb = 0;  // 0: no limit
  bool isolated = true;
};

// The limits the environment sets; a malformed value is an InputError naming the variable.
ImportLimits import_limits();

// Runs `import` for `path` in a child process within `limits` and returns its meshes. The
// parent meanwhile runs `screen` (cheap checks of its own, which may throw InputError; the
// child is then stopped). When the child's model has an animation (not data: it lives in
// the importer's scene graph), `import` runs once more in this process, which the child has
// just shown to be safe. Throws InputError (the child's own, or one naming the crash,
// timeout or memory limit), or Cancelled when tof::stop_requested() while waiting.
Model import_isolated(const std::string& path, const std::string& importer_name, const std::function<Model()>& import,
                      const std::function<void()>& screen, const ImportLimits& limits);

// True in a sanitizer build: the memory limit is not set there (sanitizers reserve terabytes
// of address space).
bool sanitized_build();

// True in the importer's child process (which is single-threaded: locks of the parent's
// threads are not taken there).
bool in_import_child();

}  // namespace tof
