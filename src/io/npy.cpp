#include "tof/io/npy.h"

#include <cstdint>
#include <cstring>
#include <regex>
#include <stdexcept>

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

NpyMatrix decode_npy_matrix(const std::string& bytes) {
  if (bytes.size() < 10 || bytes.compare(0, 6, "\x93NUMPY") != 0) throw std::runtime_error("not an .npy file");
  const int major = static_cast<unsigned char>(bytes[6]);
  size_t header_length = 0, header_start = 0;
  if (major == 1) {
    header_length = size_t(static_cast<unsigned char>(bytes[8])) | size_t(static_cast<unsigned char>(bytes[9])) << 8;
    header_start = 10;
  } else if (major == 2 || major == 3) {
    if (bytes.size() < 12) throw std::runtime_error("not an .npy file");
    for (int i = 0; i < 4; ++i) header_length |= size_t(static_cast<unsigned char>(bytes[size_t(8 + i)])) << (8 * i);
    header_start = 12;
  } else {
    throw std::runtime_error(fmt::format(".npy format version {} is not read", major));
  }
  if (header_start + header_length > bytes.size()) throw std::runtime_error("the .npy header is cut short");
  const std::string header = bytes.substr(header_start, header_length);
  std::smatch m;
  if (!std::regex_search(header, m, std::regex(R"('descr'\s*:\s*'([<>|=]?)([a-z])(\d+)')")))
    throw std::runtime_error("the .npy header has no dtype");
  const std::string order = m[1], kind = m[2];
  const int size = std::stoi(m[3]);
  if (order == ">") throw std::runtime_error("big-endian .npy data is not read");
  if (!((kind == "f" && (size == 4 || size == 8)) || (kind == "i" && size == 4)))
    throw std::runtime_error(fmt::format("dtype {}{} is not read: give float32, float64 or int32", kind, size));
  if (std::regex_search(header, std::regex(R"('fortran_order'\s*:\s*True)")))
    throw std::runtime_error("Fortran-ordered .npy data is not read: save a C-ordered array");
  if (!std::regex_search(header, m, std::regex(R"('shape'\s*:\s*\(\s*(\d+)\s*,\s*(\d+)\s*,?\s*\))")))
    throw std::runtime_error("the array is not 2-D");
  NpyMatrix out;
  const unsigned long long rows = std::stoull(m[1]), columns = std::stoull(m[2]);
  if (rows > 1u << 20 || columns > 1u << 20) throw std::runtime_error("the array is too large");
  out.rows = int(rows);
  out.columns = int(columns);
  const size_t count = size_t(rows) * size_t(columns), data_start = header_start + header_length;
  if (bytes.size() - data_start < count * size_t(size))
    throw std::runtime_error(fmt::format("the file holds {} bytes of data, the header says {}",
                                         bytes.size() - data_start, count * size_t(size)));
  out.values.resize(count);
  const char* data = bytes.data() + data_start;
  for (size_t i = 0; i < count; ++i) {  // x86-64 is little-endian, as the data
    if (kind == "f" && size == 4) {
      float v;
      std::memcpy(&v, data + 4 * i, 4);
      out.values[i] = v;
    } else if (kind == "f") {
      std::memcpy(&out.values[i], data + 8 * i, 8);
    } else {
      int32_t v;
      std::memcpy(&v, data + 4 * i, 4);
      out.values[i] = v;
    }
  }
  return out;
}

}  // namespace tof
