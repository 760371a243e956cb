// Fuzzes the .npy decoder (delay maps, light profiles): any bytes decode into a matrix whose
// size its header states, or are a std::runtime_error saying why; nothing else may happen.
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "tof/core/npy.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  try {
    const tof::NpyMatrix m = tof::decode_npy_matrix(bytes);
    if (m.rows < 0 || m.columns < 0 || m.values.size() != size_t(m.rows) * size_t(m.columns)) __builtin_trap();
  } catch (const std::runtime_error&) {}
  return 0;
}
