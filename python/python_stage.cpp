#include "python_stage.h"

#include <pybind11/stl.h>

#include <cstring>
#include <memory>
#include <set>

#include <fmt/format.h>

#include "tof/core/error.h"
#include "tof/sensor/python_stages.h"

namespace py = pybind11;

namespace tof {

py::dtype dtype_of(DType t) {
  return t == DType::f32   ? py::dtype::of<float>()
         : t == DType::i32 ? py::dtype::of<int32_t>()
                           : py::dtype::of<uint8_t>();
}

namespace {

std::vector<py::ssize_t> shape_of(const Channel& c) {
  if (c.components == 1) return {c.height, c.width};
  return {c.height, c.width, c.components};
}

}  // namespace

py::array view_of(Channel& c, const py::object& base) {
  return py::array(dtype_of(c.dtype), shape_of(c), {}, c.bytes.data(), base);
}

namespace {

// A stage written in Python: fn(channels, params) on whole frames.
class PythonStage final : public PixelStage {
 public:
  PythonStage(std::shared_ptr<py::object> fn, std::string name, std::map<std::string, double> params)
      : fn_(std::move(fn)), name_(std::move(name)), params_(std::move(params)) {}

  void run(const StageContext&, Frame& frame) const override {
    py::gil_scoped_acquire gil;
    try {
      // Views of the frame's channels: changed in place, they change the frame.
      py::capsule no_owner(&frame, [](void*) {});
      py::dict channels;
      std::map<std::string, py::object> views;
      for (auto& [name, channel] : frame.channels) {
        py::array a = view_of(channel, no_owner);
        views[name] = a;
        channels[py::str(name)] = a;
      }
      py::dict params;
      for (const auto& [k, v] : params_) params[py::str(k)] = v;
      (*fn_)(channels, params);
      // A channel the stage replaced or added is copied into the frame.
      for (const auto& [key, value] : channels) {
        const std::string name = key.cast<std::string>();
        auto it = views.find(name);
        if (it != views.end() && it->second.is(value)) continue;
        store(frame, name, py::array::ensure(value));
      }
    } catch (py::error_already_set& e) {
      throw RuntimeError(fmt::format("Python stage '{}': {}", name_, e.what()));
    }
  }

 private:
  void store(Frame& frame, const std::string& name, py::array a) const {
    if (!a) throw RuntimeError(fmt::format("Python stage '{}': channels['{}'] is not an array", name_, name));
    const Channel& any = frame.channels.begin()->second;
    const int h = any.height, w = any.width;
    const bool vector = a.ndim() == 3 && a.shape(2) == 3;
    if (!((a.ndim() == 2 || vector) && a.shape(0) == h && a.shape(1) == w))
      throw RuntimeError(fmt::format("Python stage '{}': channels['{}'] must have shape ({}, {}) or ({}, {}, 3)", name_,
                                     name, h, w, h, w));
    DType type = DType::f32;
    if (a.dtype().is(py::dtype::of<int32_t>()))
      type = DType::i32;
    else if (a.dtype().is(py::dtype::of<uint8_t>()) || a.dtype().is(py::dtype::of<bool>()))
      type = DType::u8;
    py::array converted = py::array(dtype_of(type), a.request().shape);
    converted[py::slice(py::none(), py::none(), py::none())] = a;  // numpy converts and copies
    Channel& c = frame.add(name, type, w, h, vector ? 3 : 1);
    std::memcpy(c.bytes.data(), converted.data(), c.bytes.size());
  }

  std::shared_ptr<py::object> fn_;
  std::string name_;
  std::map<std::string, double> params_;
};

}  // namespace

void register_python_stage(StageRegistry& registry, const std::string& name, py::function fn,
                           const std::string& summary, std::vector<std::string> writes) {
  static std::set<std::string> python_stages;
  if (registry.find(name) && !python_stages.count(name))
    throw py::value_error(fmt::format("'{}' is a built-in stage; choose another name", name));
  python_stages.insert(name);
  StageInfo info;
  info.name = name;
  info.summary = summary.empty() ? "A stage written in Python." : summary;
  info.takes_any_number = true;  // its [[pipeline]] table's numbers over [parameters]
  info.writes = std::move(writes);
  info.adds_undeclared_channels = true;  // whatever else the function puts into the dict
  // The function outlives every pipeline built from it; it is released with the GIL held.
  auto shared = std::shared_ptr<py::object>(new py::object(std::move(fn)), [](py::object* o) {
    py::gil_scoped_acquire gil;
    delete o;
  });
  // Defined again (a notebook's cell run twice) replaces the last definition.
  registry.replace_pixel(std::move(info), StageRegistry::PixelFactory([shared, name](const StageParams& p) {
                           return std::make_unique<PythonStage>(
                               shared, name, std::map<std::string, double>(p.values.begin(), p.values.end()));
                         }));
}

void load_python_function_stage(const std::string& module, const std::string& function,
                                const std::string& scene_directory, const SourceLoc& where, StageRegistry& registry) {
  py::gil_scoped_acquire gil;
  const std::string spec = module + ":" + function;
  py::object fn;
  try {
    py::list path = py::module_::import("sys").attr("path");
    if (!scene_directory.empty() && !path.contains(py::str(scene_directory))) path.insert(0, py::str(scene_directory));
    py::module_ m = py::module_::import(module.c_str());
    if (!py::hasattr(m, function.c_str()))
      throw InputError(
          where, fmt::format("python = \"{}\": module '{}' ({}) has no '{}'", spec, module,
                             py::str(py::getattr(m, "__file__", py::str("built in"))).cast<std::string>(), function));
    fn = m.attr(function.c_str());
  } catch (py::error_already_set& e) {
    throw InputError(where, fmt::format("python = \"{}\": cannot import module '{}': {}", spec, module, e.what()));
  }
  if (!PyCallable_Check(fn.ptr()))
    throw InputError(where, fmt::format("python = \"{}\": '{}' is not a function", spec, function));
  // The first line of its docstring is the stage's summary.
  std::string summary = fmt::format("Python function {} (from the scene's [[pipeline]] python key).", spec);
  if (py::hasattr(fn, "__doc__") && !fn.attr("__doc__").is_none()) {
    const std::string doc = fn.attr("__doc__").cast<std::string>();
    const auto start = doc.find_first_not_of(" \t\n");
    if (start != std::string::npos) summary = doc.substr(start, doc.find('\n', start) - start);
  }
  std::vector<std::string> writes;
  if (py::hasattr(fn, "writes")) {
    try {
      writes = fn.attr("writes").cast<std::vector<std::string>>();
    } catch (const py::cast_error&) {
      throw InputError(where,
                       fmt::format("python = \"{}\": {}.writes must be a list of channel names", spec, function));
    }
  }
  register_python_stage(registry, python_stage_name(spec), fn.cast<py::function>(), summary, std::move(writes));
}

}  // namespace tof
