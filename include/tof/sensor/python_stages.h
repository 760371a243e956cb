#pragma once
// Stages written in Python, from a scene file: `[[pipeline]] python = "module:function"`
// (docs/stages.md, "Python stages"). The table's stage is "python:module:function".
//
// The library does not embed Python. A front end that can run Python installs the loader:
// the Python module (in the caller's interpreter) and the tofsim command (in an interpreter
// it starts on first use). Without one, such a table is an error that says where it works.
#include <functional>
#include <string>

#include "tof/core/source_loc.h"
#include "tof/scene/scene_desc.h"  // python_stage_name
#include "tof/sensor/registry.h"

namespace tof {

// Imports `module` (looked for in `scene_directory` first, then Python's path), takes its
// `function` and registers it as python_stage_name(spec); throws InputError at `where`.
using PythonStageLoader =
    std::function<void(const std::string& module, const std::string& function, const std::string& scene_directory,
                       const SourceLoc& where, StageRegistry& registry)>;
void set_python_stage_loader(PythonStageLoader loader);

// Registers the stage of `spec` ("module:function") through the installed loader, once per
// process. Throws InputError at `where` for a malformed spec, without a loader, or for what
// the loader refuses.
void load_python_stage(const std::string& spec, const std::string& scene_directory, const SourceLoc& where,
                       StageRegistry& registry);

}  // namespace tof
