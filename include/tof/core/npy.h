#pragma once
// NumPy .npy (format version 1.0): little-endian, C order, shape (H, W) or (H, W, C).
#include <string>
#include <vector>

#include "tof/core/frame.h"

namespace tof {

std::string encode_npy(const Channel& channel);
// The .npy file's bytes before the channel's own (magic, version, header): encode_npy is this
// followed by channel.bytes, which a writer can then write from where they are.
std::string npy_header(const Channel& channel);

// A 2-D array read from an .npy file (float32, float64 or int32, C order, version 1 or 2).
struct NpyMatrix {
  int rows = 0, columns = 0;
  std::vector<double> values;  // row-major
};
// Throws std::runtime_error saying what is wrong (not an .npy file, another dtype, not 2-D, short).
NpyMatrix decode_npy_matrix(const std::string& bytes);

}  // namespace tof
