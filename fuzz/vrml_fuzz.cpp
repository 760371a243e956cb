// Fuzzes VRML97 loading: tofsim's own screen runs in this process (and is what the fuzzer
// sees), Coin3D in the importer's child process, so a crash of Coin's must come back as an
// InputError. Anything else (a crash here, another exception) is a finding. Built a second
// time as vrml_inproc_fuzz with TOF_FUZZ_IN_PROCESS (fuzz/in_process.h).
#include <cstddef>
#include <cstdint>

#include "fuzz_file.h"
#include "in_process.h"
#include "tof/core/error.h"
#include "tof/import/model_loader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = tof::fuzz::write_scratch(".wrl", data, size);
  try {
    const tof::Model model = tof::load_model(path);
    if (model.triangle_count() == 0) __builtin_trap();  // a loaded model has geometry
    tof::fuzz::check_round_trip(model);
  } catch (const tof::InputError&) {}
  return 0;
}
