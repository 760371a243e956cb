#include "embedded_python.h"

#include <pybind11/embed.h>

#include <mutex>

#include "python_stage.h"
#include "tof/sensor/python_stages.h"

namespace py = pybind11;

namespace tof {
namespace {

// Starts the interpreter once, then gives up the GIL so that any thread (the render loop,
// the viewer's worker) takes it for a stage's call. It is never finalised: stages live in
// the registry until the process ends, and Python's own shutdown is not needed for that.
void start_interpreter() {
  static std::once_flag once;
  std::call_once(once, [] {
    // No signal handlers: tofsim's own SIGINT / SIGTERM handling stops a render cleanly.
    py::initialize_interpreter(false);
    PyEval_SaveThread();
  });
}

}  // namespace

void enable_embedded_python_stages() {
  set_python_stage_loader([](const std::string& module, const std::string& function, const std::string& directory,
                             const SourceLoc& where, StageRegistry& registry) {
    start_interpreter();
    load_python_function_stage(module, function, directory, where, registry);
  });
}

}  // namespace tof
