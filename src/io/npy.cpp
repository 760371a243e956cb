#include "tof/io/npy.h"

#include <fmt/format.h>

namespace tof {

std::string encode_npy(const Channel& c) {
  const char* descr = c.dtype == DType::f32 ? "<f4" : c.dtype == DType::i32 ? "<i4" : "|u1";
  std::string shape = c.components == 1 ? fmt::format("({}, {})", c.height, c.width)
                                        : fmt::format("({}, {}, {})", c.height, c.width, c.components);
  std::string header = fmt::format("{{'descr': '{}', 'fortran_order': False, 'shape': {}, }}", descr, shape);
  // Magic (6) + version (2) + length (2) + header + newline, padded to a multiple of 64.
  const size_t unpadded = 10 + header.size() + 1;
  header.append((64 - unpadded % 64) % 64, ' ');
  header.push_back('\n');
  std::string out;
  out.reserve(10 + header.size() + c.bytes.size());
  out.append("\x93NUMPY\x01\x00", 8);
  out.push_back(static_cast<char>(header.size() & 0xff));
  out.push_back(static_cast<char>(header.size() >> 8));
  out += header;
  // x86-64 is little-endian: the bytes are already in .npy order.
  out.append(reinterpret_cast<const char*>(c.bytes.data()), c.bytes.size());
  return out;
}

}  // namespace tof
