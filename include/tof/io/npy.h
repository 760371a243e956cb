#pragma once
// NumPy .npy (format version 1.0): little-endian, C order, shape (H, W) or (H, W, C).
#include <string>

#include "tof/core/frame.h"

namespace tof {

std::string encode_npy(const Channel& channel);

}  // namespace tof
