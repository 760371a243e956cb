#pragma once
// The in-process mode of the importer targets (built with TOF_FUZZ_IN_PROCESS): the loaders
// run in the fuzzing process (where libFuzzer sees their coverage and runs hundreds of inputs
// a second instead of forking a child per input), and a loaded model goes through the
// serialisation the child uses, which must give it back whole. A crash in a third-party reader
// is then a finding in this mode; the forking targets check that tofsim survives it.
#include "tof/import/model_loader.h"

#ifdef TOF_FUZZ_IN_PROCESS
#include <sys/mman.h>
#include <unistd.h>

#include <cstdlib>
#include <string>

#include "../src/import/model_serialization.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  ::setenv("TOFSIM_IMPORT_ISOLATION", "0", 1);
  return 0;
}
#endif

namespace tof::fuzz {

// In process: a static model as the parent would get it from the child must be the same
// model. Forking: nothing to check here (the model came through the pipe already).
inline void check_round_trip([[maybe_unused]] const Model& model) {
#ifdef TOF_FUZZ_IN_PROCESS
  if (model.animation) return;  // animated models do not cross the pipe
  const int fd = ::memfd_create("tofsim-fuzz-model", MFD_CLOEXEC);
  if (fd < 0) __builtin_trap();
  if (!write_meshes(fd, model)) __builtin_trap();
  const off_t size = ::lseek(fd, 0, SEEK_END);
  std::string bytes(size_t(size), '\0');
  if (::pread(fd, bytes.data(), bytes.size(), 0) != ssize_t(size)) __builtin_trap();
  ::close(fd);
  if (read_meshes(bytes).triangle_count() != model.triangle_count()) __builtin_trap();
#endif
}

}  // namespace tof::fuzz
