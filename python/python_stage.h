#pragma once
// Stages written in Python, shared by the Python module (tofsim.register_stage, and scenes
// with [[pipeline]] python = "module:function" built from Python) and the tofsim command,
// which runs them in an embedded interpreter. The caller holds no GIL requirement: every
// call here takes it.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <string>
#include <vector>

#include "tof/core/frame.h"
#include "tof/core/source_loc.h"
#include "tof/sensor/registry.h"

namespace tof {

// The numpy dtype of a channel's type.
pybind11::dtype dtype_of(DType t);
// A numpy array over a channel's memory; `base` keeps that memory alive.
pybind11::array view_of(Channel& c, const pybind11::object& base);

// Registers fn(channels, params) as the pixel stage `name` (a Python stage may be registered
// again; a built-in's name raises ValueError). `writes` are the channels it adds, so that they
// are wired, listed in meta.json and written by default. Needs the GIL.
void register_python_stage(StageRegistry& registry, const std::string& name, pybind11::function fn,
                           const std::string& summary, std::vector<std::string> writes = {});

// The loader of set_python_stage_loader: imports `module` with `scene_directory` first on
// sys.path and registers its `function` as python_stage_name("module:function"): its
// docstring's first line is the summary, a `writes` attribute (a list of channel names) the
// channels it adds.
void load_python_function_stage(const std::string& module, const std::string& function,
                                const std::string& scene_directory, const SourceLoc& where, StageRegistry& registry);

}  // namespace tof
