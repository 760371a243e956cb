#include "tof/core/npy.h"

#include <cstdint>
#include <cstring>
#include <stdexcept>

#include <fmt/format.h>

namespace tof {

std::string npy_header(const Channel& c) {
  const char* descr = c.dtype == DType::f32 ? "<f4" : c.dtype == DType::i32 ? "<i4" : "|u1";
  std::string shape = c.components == 1 ? fmt::format("({}, {})", c.height, c.width)
                                        : fmt::format("({}, {}, {})", c.height, c.width, c.components);
  std::string header = fmt::format("{{'descr': '{}', 'fortran_order': False, 'shape': {}, }}", descr, shape);
  // Magic (6) + version (2) + length (2) + header + newline, padded to a multiple of 64.
  const size_t unpadded = 10 + header.size() + 1;
  header.append((64 - unpadded % 64) % 64, ' ');
  header.push_back('\n');
  std::string out;
  out.reserve(10 + header.size());
  out.append("\x93NUMPY\x01\x00", 8);
  out.push_back(static_cast<char>(header.size() & 0xff));
  out.push_back(static_cast<char>(header.size() >> 8));
  out += header;
  return out;
}

std::string encode_npy(const Channel& c) {
  std::string out = npy_header(c);
  // x86-64 is little-endian: the bytes are already in .npy order.
  out.append(reinterpret_cast<const char*>(c.bytes.data()), c.bytes.size());
  return out;
}

namespace {

// The .npy header: a Python dict literal, {'descr': '<f4', 'fortran_order': False, 'shape': (H, W), }.
// Read by a small parser (no regular expressions: their backtracking recursed on long runs of
// spaces), strict about what NumPy writes: string keys, a string dtype, True or False, a tuple
// of small non-negative integers.
struct NpyHeader {
  std::string descr;
  bool fortran_order = false;
  std::vector<unsigned long long> shape;
  bool has_descr = false, has_order = false, has_shape = false;
};

class HeaderParser {
 public:
  explicit HeaderParser(const std::string& text) : s_(text) {}
  NpyHeader parse() {
    NpyHeader h;
    expect('{');
    while (true) {
      skip_space();
      if (peek() == '}') break;
      const std::string key = quoted("a key");
      expect(':');
      skip_space();
      if (key == "descr") {
        if (peek() != '\'' && peek() != '"')
          throw std::runtime_error("the .npy dtype is structured (a list or dict): only plain dtypes are read");
        h.descr = quoted("the dtype");
        h.has_descr = true;
      } else if (key == "fortran_order") {
        h.fortran_order = boolean();
        h.has_order = true;
      } else if (key == "shape") {
        h.shape = tuple();
        h.has_shape = true;
      } else {
        throw std::runtime_error(fmt::format("the .npy header has an unknown key '{}'", key));
      }
      skip_space();
      if (peek() == ',') {
        ++i_;
        continue;
      }
      skip_space();
      if (peek() != '}') throw error("',' or '}'");
    }
    ++i_;
    skip_space();
    if (i_ != s_.size()) throw error("the end of the header");
    return h;
  }

 private:
  char peek() const { return i_ < s_.size() ? s_[i_] : '\0'; }
  void skip_space() {
    while (i_ < s_.size() && (s_[i_] == ' ' || s_[i_] == '\n' || s_[i_] == '\t' || s_[i_] == '\r')) ++i_;
  }
  std::runtime_error error(const char* what) const {
    return std::runtime_error(fmt::format("the .npy header is malformed: expected {} at byte {}", what, i_));
  }
  void expect(char c) {
    skip_space();
    if (peek() != c) throw error(c == '{' ? "'{'" : c == ':' ? "':'" : "a delimiter");
    ++i_;
  }
  std::string quoted(const char* what) {
    skip_space();
    const char q = peek();
    if (q != '\'' && q != '"') throw error(what);
    const size_t end = s_.find(q, i_ + 1);
    if (end == std::string::npos || end - i_ > 64) throw error(what);
    std::string out = s_.substr(i_ + 1, end - i_ - 1);
    i_ = end + 1;
    return out;
  }
  bool boolean() {
    if (s_.compare(i_, 4, "True") == 0) return i_ += 4, true;
    if (s_.compare(i_, 5, "False") == 0) return i_ += 5, false;
    throw std::runtime_error("the .npy header's fortran_order must be True or False");
  }
  std::vector<unsigned long long> tuple() {
    if (peek() != '(') throw error("a shape tuple");
    ++i_;
    std::vector<unsigned long long> out;
    while (true) {
      skip_space();
      if (peek() == ')') break;
      if (!(peek() >= '0' && peek() <= '9')) throw error("a dimension");
      unsigned long long v = 0;
      int digits = 0;
      for (; peek() >= '0' && peek() <= '9'; ++i_)
        if (++digits > 12 || (v = v * 10 + unsigned(peek() - '0')) > (1ull << 40))
          throw std::runtime_error("the array is too large");
      out.push_back(v);
      if (out.size() > 32) throw std::runtime_error("the array has too many dimensions");
      skip_space();
      if (peek() == ',')
        ++i_;
      else if (peek() != ')')
        throw error("',' or ')'");
    }
    ++i_;
    return out;
  }
  const std::string& s_;
  size_t i_ = 0;
};

}  // namespace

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
  if (header_length > (1u << 16)) throw std::runtime_error("the .npy header is longer than 64 KiB");
  const NpyHeader h = HeaderParser(bytes.substr(header_start, header_length)).parse();
  if (!h.has_descr) throw std::runtime_error("the .npy header has no dtype");
  if (!h.has_shape) throw std::runtime_error("the .npy header has no shape");
  const std::string& d = h.descr;
  const std::string order = !d.empty() && std::string("<>|=").find(d[0]) != std::string::npos ? d.substr(0, 1) : "";
  const std::string type = d.substr(order.size());
  if (order == ">") throw std::runtime_error("big-endian .npy data is not read");
  if (type != "f4" && type != "f8" && type != "i4")
    throw std::runtime_error(fmt::format("dtype '{}' is not read: give float32, float64 or int32", d));
  const std::string kind = type.substr(0, 1);
  const int size = type[1] - '0';
  if (h.fortran_order) throw std::runtime_error("Fortran-ordered .npy data is not read: save a C-ordered array");
  if (h.shape.size() != 2)
    throw std::runtime_error(fmt::format("the array is not 2-D ({} dimensions)", h.shape.size()));
  NpyMatrix out;
  const unsigned long long rows = h.shape[0], columns = h.shape[1];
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
