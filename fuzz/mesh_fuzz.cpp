// Fuzzes mesh loading through Assimp: the first byte picks the format, the rest is the
// file. tofsim's header screens run here; Assimp runs in the importer's child process, so a
// crash, abort or hang there must come back as an InputError. Built a second time as
// mesh_inproc_fuzz with TOF_FUZZ_IN_PROCESS (fuzz/in_process.h).
#include <cstddef>
#include <cstdint>

#include "fuzz_file.h"
#include "in_process.h"
#include "tof/core/error.h"
#include "tof/import/model_loader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  static const char* const kExtensions[] = {".ply", ".off", ".obj", ".stl"};
  const std::string path = tof::fuzz::write_scratch(kExtensions[data[0] % 4], data + 1, size - 1);
  try {
    const tof::Model model = tof::load_model(path);
    if (model.triangle_count() == 0) __builtin_trap();
    tof::fuzz::check_round_trip(model);
  } catch (const tof::InputError&) {}
  return 0;
}
