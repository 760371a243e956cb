// The Python module (README.md, "Python"): tofsim.Simulator, register_stage, SceneError.
// Built as tofsim._tofsim; python/tofsim/__init__.py re-exports it with the Dask helpers.
#include <cmath>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <memory>
#include <set>

#include <fmt/format.h>

#include "tof/core/error.h"
#include "tof/io/meta.h"
#include "tof/io/output.h"
#include "tof/sensor/pipeline.h"
#include "tof/sensor/registry.h"
#include "python_stage.h"
#include "tof/render_job.h"
#include "tof/sensor/python_stages.h"
#include "tof/sensor/scene_code.h"
#include "tof/simulator.h"

namespace py = pybind11;
using namespace tof;

namespace {

// A Python value as the TOML text of a --set override. numpy scalars and arrays count as the
// Python values their tolist() gives; a float stays a TOML float (2.0, not 2).
// A Python value as TOML text. Nesting is bounded (a list that holds itself, or one 100,000
// deep, recursed until the interpreter crashed), and a numpy value must become a plain Python
// one (np.longdouble's tolist() gives itself back).
std::string toml_value(const py::handle& v, const std::string& key, int depth = 0) {
  constexpr int kMaxDepth = 32;
  if (depth > kMaxDepth)
    throw InputError(
        fmt::format("overrides['{}']: the value is nested more than {} deep (or holds itself)", key, kMaxDepth));
  if (!py::isinstance<py::str>(v) && py::hasattr(v, "tolist") && py::hasattr(v, "dtype")) {
    const py::object plain = v.attr("tolist")();
    if (py::hasattr(plain, "dtype"))
      throw InputError(
          fmt::format("overrides['{}']: a numpy value of dtype {} has no plain Python value (use float "
                      "or int)",
                      key, std::string(py::str(v.attr("dtype")))));
    return toml_value(plain, key, depth + 1);
  }
  if (py::isinstance<py::bool_>(v)) return v.cast<bool>() ? "true" : "false";
  if (py::isinstance<py::int_>(v)) {
    try {
      return std::to_string(v.cast<long long>());
    } catch (const py::cast_error&) {
      throw InputError(
          fmt::format("overrides['{}']: the integer {} does not fit 64 bits", key, std::string(py::str(v))));
    }
  }
  if (py::isinstance<py::float_>(v)) {
    const double x = v.cast<double>();
    if (!std::isfinite(x)) return std::isnan(x) ? "nan" : x > 0 ? "inf" : "-inf";
    std::string text = fmt::format("{}", x);
    if (text.find_first_of(".eE") == std::string::npos) text += ".0";
    return text;
  }
  if (py::isinstance<py::str>(v)) {
    std::string out = "\"";
    for (char c : v.cast<std::string>()) {
      if (c == '"' || c == '\\') out += '\\';
      out += c;
    }
    return out + "\"";
  }
  if (py::isinstance<py::list>(v) || py::isinstance<py::tuple>(v)) {
    std::vector<std::string> items;
    for (const auto& item : v) items.push_back(toml_value(item, key, depth + 1));
    return fmt::format("[{}]", fmt::join(items, ", "));
  }
  if (py::isinstance<py::dict>(v)) {
    std::vector<std::string> items;
    for (const auto& [name, value] : v.cast<py::dict>())
      items.push_back(fmt::format("{} = {}", py::str(name).cast<std::string>(), toml_value(value, key, depth + 1)));
    return fmt::format("{{ {} }}", fmt::join(items, ", "));
  }
  throw InputError(
      fmt::format("overrides['{}']: a value must be a bool, number, string, list, dict, numpy value or "
                  "None, not {}",
                  key, std::string(py::str(v.get_type()))));
}

// A dict of dotted key -> value, like --set; None removes the key, like --unset (removals
// first, as on the command line).
std::vector<Override> overrides_of(const py::object& overrides) {
  std::vector<Override> out;
  if (overrides.is_none()) return out;
  const py::dict dict = overrides.cast<py::dict>();
  for (const auto& [key, value] : dict)
    if (value.is_none()) {
      Override removal{key.cast<std::string>(), "", true, true};
      if (removal.key.empty()) throw InputError("overrides: a key is a dotted path, not ''");
      out.push_back(removal);
    }
  for (const auto& [key, value] : dict)
    if (!value.is_none())
      out.push_back({key.cast<std::string>(), toml_value(value, key.cast<std::string>()), false, true});
  return out;
}

// A 4 x 4 float64 array of a matrix (row-major, as meta.json's rows).
py::array_t<double> matrix_array(const Eigen::Matrix4d& m) {
  py::array_t<double> out({4, 4});
  auto a = out.mutable_unchecked<2>();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) a(r, c) = m(r, c);
  return out;
}

py::object json_to_python(const nlohmann::json& j) { return py::module_::import("json").attr("loads")(j.dump()); }

// What `channels` selects (None: the default channels), checked like --channels.
std::vector<std::string> selected_channels(const Simulator& sim, const py::object& channels) {
  if (channels.is_none()) return sim.default_channels();
  return sim.select_channels(channels.cast<std::vector<std::string>>());
}

// format_options: a dict {"exr.pixel_type": "half", ...} as "KEY=VALUE" strings.
std::vector<std::string> format_options_of(const py::dict& options) {
  std::vector<std::string> out;
  for (const auto& [key, value] : options)
    out.push_back(py::str(key).cast<std::string>() + "=" + py::str(value).cast<std::string>());
  return out;
}

}  // namespace

PYBIND11_MODULE(_tofsim, m) {
  m.doc() = "tofsim: a simulator of time-of-flight (PMD / AMCW) cameras (the C++ core).";
  // InputError -> tofsim.SceneError(ValueError) with the FILE:LINE:COL message.
  static py::exception<InputError> scene_error(m, "SceneError", PyExc_ValueError);
  scene_error.doc() = "A scene, override or argument tofsim cannot use; str() is FILE:LINE:COL: error: ...";
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InputError& e) {
      scene_error(e.what());
    }
  });

  py::class_<Simulator, std::shared_ptr<Simulator>>(m, "Simulator", R"doc(
A scene ready to simulate: Simulator(path, overrides=None, seed=0, allow_scene_code=False).

path       the scene file (TOML, format = 1; see docs/scene-format.md)
overrides  dict of dotted key -> value, like --set: {"sensor.noise": False,
           "object.wall.nir_reflectivity": 0.3, "sensor.resolution": [320, 240]};
           numpy values are taken as Python ones, None removes a key (like --unset)
seed       seed of every random process; the same seed gives the same bytes
allow_scene_code
           let the scene load the code it names (a stage plugin's library, a Python
           stage's module), which runs with your rights; without it (and without
           TOFSIM_ALLOW_SCENE_CODE=1 in the environment) such a scene raises SceneError

Raises SceneError (a ValueError) with FILE:LINE:COL for anything wrong in the scene.)doc")
      .def(py::init([](const std::string& path, const py::object& overrides, uint64_t seed, bool allow_scene_code) {
             std::vector<Override> o = overrides_of(overrides);
             py::gil_scoped_release release;
             // This thread's policy while it builds this simulator: others may build theirs.
             const ScopedSceneCodePolicy policy(allow_scene_code ? SceneCodePolicy::allow : SceneCodePolicy::ask);
             SceneDesc desc = parse_scene_file(path, o);
             check_frame_fits_memory(desc);  // as tofsim render: before anything is loaded
             return std::make_shared<Simulator>(std::move(desc), seed);
           }),
           py::arg("path"), py::arg("overrides") = py::none(), py::arg("seed") = 0, py::arg("allow_scene_code") = false)
      .def_property_readonly("frame_count", &Simulator::frame_count, "Frames of the sequence (sequence.frames).")
      .def_property_readonly("channels", &Simulator::available_channels,
                             "Every channel render() returns: the ground truth and what the pipeline writes.")
      .def_property_readonly(
          "meta",
          [](const Simulator& sim) {
            RunInfo run{sim.seed(), sim.default_channels(), sim.phase_unit(), {"npy"}, {}, sim.input_files()};
            run.objects = sim.object_names();
            run.stages = sim.pipeline().names();
            run.pooled_frames = sim.pooled_frames();
            run.camera_to_world = [&sim](double time_s) { return sim.camera_to_world(time_s); };
            return json_to_python(make_meta(sim.desc(), sim.intrinsics(), run));
          },
          "meta.json of a default run as a dict: intrinsics, schedule, channels, the resolved scene.")
      .def(
          "render",
          [](const Simulator& sim, int frame_index) {
            if (frame_index < 0 || frame_index >= sim.frame_count())
              throw py::index_error(
                  fmt::format("frame {} is outside the sequence (0 .. {})", frame_index, sim.frame_count() - 1));
            std::shared_ptr<Frame> frame;
            {
              py::gil_scoped_release release;  // other Python threads run while C++ renders
              frame = std::make_shared<Frame>(sim.render(frame_index));
              sim.add_flow(*frame);
            }
            // The arrays share the frame's memory; the capsule keeps it alive while any array is.
            auto* holder = new std::shared_ptr<Frame>(frame);
            py::capsule owner(holder, [](void* p) { delete static_cast<std::shared_ptr<Frame>*>(p); });
            py::dict out;
            for (auto& [name, channel] : frame->channels) out[py::str(name)] = view_of(channel, owner);
            // The camera's poses, as meta.json's frame entry gives them.
            const FrameTiming timing = sim.timing(frame_index);
            out["camera_to_world"] = matrix_array(sim.camera_to_world(timing.gt_time_s));
            py::list exposures;
            for (const Exposure& e : timing.exposures)
              exposures.append(matrix_array(sim.camera_to_world(e.middle_time_s())));
            out["exposure_camera_to_world"] = py::module_::import("numpy").attr("stack")(exposures);
            return out;
          },
          py::arg("frame"), R"doc(
Simulates frame `frame` (0 <= frame < frame_count; IndexError otherwise) and returns a dict
channel name -> numpy array: float32 / int32 / uint8, shape (H, W) or (H, W, 3), the same
bytes as the command line's npy files (flow and scene_flow included, which the command line
writes on request). Two more entries are the camera's poses as meta.json's
frame entry gives them: "camera_to_world" (4, 4) float64 at the frame's gt_time_s and
"exposure_camera_to_world" (phase images, 4, 4) at each exposure's middle, from the OpenCV
camera frame (x right, y down, z forward) to world coordinates. The arrays share one buffer per frame (no copy); it lives while any of
them does. The GIL is released while the frame renders.)doc")
      .def(
          "write_meta",
          [](const Simulator& sim, const std::string& out_dir, const py::object& channels,
             const std::vector<std::string>& formats, const py::dict& format_options) {
            const auto selected = selected_channels(sim, channels);
            ExportContext context = sim.export_context(out_dir, selected);
            context.format_options = format_options_of(format_options);
            OutputDirectory out(context, formats);
            RunInfo run{sim.seed(), selected, sim.phase_unit(), formats, out.non_default_options(), sim.input_files()};
            run.objects = sim.object_names();
            run.stages = sim.pipeline().names();
            run.pooled_frames = sim.pooled_frames();
            py::gil_scoped_release release;
            const nlohmann::json head = make_meta(sim.desc(), sim.intrinsics(), run, false);
            const FolderLock lock = out.claim(head, FolderLock::Mode::exclusive);
            out.write_meta(head, sim.desc(), sim.seed());
          },
          py::arg("out_dir"), py::arg("channels") = py::none(), py::arg("formats") = std::vector<std::string>{"npy"},
          py::arg("format_options") = py::dict(), R"doc(
Creates the output folders and writes meta.json as `tofsim render` does (format_options as
in write_frames). Raises SceneError
when out_dir holds another run's output (naming the first difference) or a render is
writing into it; removes temporary files a killed run left there.)doc")
      .def(
          "write_frames",
          [](const Simulator& sim, const std::string& out_dir, const std::vector<int>& frames,
             const py::object& channels, const std::vector<std::string>& formats, bool resume,
             const py::dict& format_options) {
            RenderJob job;
            job.output = out_dir;
            job.frames = frames;
            job.channels = selected_channels(sim, channels);
            job.formats = formats;
            job.format_options = format_options_of(format_options);
            job.resume = resume;
            // Shared: the workers of one distributed run write side by side, but never beside a
            // render or into another run's folder.
            job.lock = FolderLock::Mode::shared;
            py::gil_scoped_release release;
            return run_render_job(sim, job).rendered;
          },
          py::arg("out_dir"), py::arg("frames"), py::arg("channels") = py::none(),
          py::arg("formats") = std::vector<std::string>{"npy"}, py::arg("resume") = true,
          py::arg("format_options") = py::dict(), R"doc(
Renders `frames` into out_dir in the command line's layout and formats (the same bytes as
`tofsim render`), each file atomically; format_options are --format-option's, as a dict
{"exr.pixel_type": "half", "npz.compression_level": 6}; with resume=True frames already complete are
skipped. Returns the frames it rendered. Safe to run for disjoint frames in several processes
at once (what tofsim.render_on_dask does). Raises SceneError, writing nothing, when out_dir
holds another run's output or a render is writing into it; writes meta.json when the folder
has none.)doc");

  // Scenes built here may name Python functions themselves ([[pipeline]] python = "module:function").
  set_python_stage_loader(&load_python_function_stage);

  m.def(
      "register_stage",
      [](const std::string& name, py::function fn, const std::string& summary, std::vector<std::string> writes) {
        register_python_stage(StageRegistry::global(), name, std::move(fn), summary, std::move(writes));
      },
      py::arg("name"), py::arg("fn"), py::arg("summary") = "", py::arg("writes") = std::vector<std::string>{},
      R"doc(
Registers a stage written in Python, usable as [[pipeline]] stage = "name" (a scene can also
name a function itself: [[pipeline]] python = "module:function").

fn(channels, params) is called for every frame after the stages before it: `channels` is a
dict of numpy arrays over the frame's channels (change them in place, or assign a new array
of shape (H, W) / (H, W, 3) to replace or add a channel); `params` holds the numbers of the
stage's own [[pipeline]] table over the scene's [parameters]. The arrays are valid during the
call only (copy what you keep). Registering a built-in stage's name raises ValueError; a
Python stage's name may be registered again (the new function is used by simulators built
afterwards). `writes` lists the channels fn adds: they are then written by default and can
be read by later stages' declarations.)doc");
}
