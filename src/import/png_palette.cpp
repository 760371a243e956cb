#include "tof/import/png_palette.h"

#include <zlib.h>

#include <cstdint>
#include <cstdlib>
#include <stdexcept>
#include <vector>

#include <fmt/format.h>

namespace tof {
namespace {

uint32_t be32(const std::string& s, size_t at) {
  return uint32_t(uint8_t(s[at])) << 24 | uint32_t(uint8_t(s[at + 1])) << 16 | uint32_t(uint8_t(s[at + 2])) << 8 |
         uint32_t(uint8_t(s[at + 3]));
}

int paeth(int a, int b, int c) {
  const int p = a + b - c, pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
  return pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
}

}  // namespace

void check_png_palette_indices(const std::string& s) {
  if (s.size() < 8 || s.compare(0, 8, "\x89PNG\r\n\x1a\n") != 0) return;
  uint32_t width = 0, height = 0;
  int depth = 0, colour = -1, interlace = 0;
  size_t palette = 0;
  std::string idat;
  for (size_t at = 8; at + 12 <= s.size();) {
    const uint32_t length = be32(s, at);
    if (length > s.size() - at - 12) break;  // cut short: stb_image reports it
    const std::string type = s.substr(at + 4, 4);
    if (type == "IHDR" && length >= 13) {
      width = be32(s, at + 8), height = be32(s, at + 12);
      depth = uint8_t(s[at + 16]), colour = uint8_t(s[at + 17]), interlace = uint8_t(s[at + 20]);
      if (colour != 3) return;
    } else if (type == "PLTE") {
      palette = length / 3;
    } else if (type == "IDAT") {
      idat.append(s, at + 8, length);
    } else if (type == "IEND") {
      break;
    }
    at += 12 + size_t(length);
  }
  if (colour != 3 || width == 0 || height == 0) return;
  if (depth != 1 && depth != 2 && depth != 4 && depth != 8)
    throw std::runtime_error(fmt::format("a palette PNG with bit depth {}", depth));
  if (double(width) * height > double(1 << 28)) throw std::runtime_error("the image has more than 2^28 texels");
  // The passes (one, or Adam7's seven) and the bytes they take, filter bytes included.
  struct Pass {
    uint32_t x0, y0, dx, dy;
  };
  const std::vector<Pass> passes = interlace ? std::vector<Pass>{{0, 0, 8, 8}, {4, 0, 8, 8}, {0, 4, 4, 8}, {2, 0, 4, 4},
                                                                 {0, 2, 2, 4}, {1, 0, 2, 2}, {0, 1, 1, 2}}
                                             : std::vector<Pass>{{0, 0, 1, 1}};
  size_t total = 0;
  for (const Pass& p : passes) {
    const size_t w = width > p.x0 ? (width - p.x0 + p.dx - 1) / p.dx : 0,
                 h = height > p.y0 ? (height - p.y0 + p.dy - 1) / p.dy : 0;
    if (w && h) total += h * (1 + (w * size_t(depth) + 7) / 8);
  }
  std::vector<uint8_t> raw(total);
  z_stream z{};
  if (inflateInit(&z) != Z_OK) throw std::runtime_error("zlib cannot start");
  z.next_in = reinterpret_cast<Bytef*>(idat.data());
  z.avail_in = uInt(idat.size());
  z.next_out = raw.data();
  z.avail_out = uInt(raw.size());
  const int status = inflate(&z, Z_FINISH);
  const size_t got = raw.size() - z.avail_out;
  inflateEnd(&z);
  if ((status != Z_STREAM_END && status != Z_BUF_ERROR) || got < raw.size())
    throw std::runtime_error("the palette PNG's image data is cut short or corrupt");
  size_t at = 0;
  for (const Pass& p : passes) {
    const size_t w = width > p.x0 ? (width - p.x0 + p.dx - 1) / p.dx : 0,
                 h = height > p.y0 ? (height - p.y0 + p.dy - 1) / p.dy : 0;
    if (!w || !h) continue;
    const size_t row = (w * size_t(depth) + 7) / 8;
    std::vector<uint8_t> previous(row, 0), current(row);
    for (size_t y = 0; y < h; ++y) {
      const uint8_t filter = raw[at++];
      for (size_t i = 0; i < row; ++i) {
        const int a = i ? current[i - 1] : 0, b = previous[i], c = i ? previous[i - 1] : 0, x = raw[at + i];
        const int value = filter == 0   ? x
                          : filter == 1 ? x + a
                          : filter == 2 ? x + b
                          : filter == 3 ? x + (a + b) / 2
                          : filter == 4 ? x + paeth(a, b, c)
                                        : -1;
        if (value < 0) throw std::runtime_error(fmt::format("the palette PNG has an unknown row filter {}", filter));
        current[i] = uint8_t(value);
      }
      at += row;
      for (size_t u = 0; u < w; ++u) {
        const size_t bit = u * size_t(depth);
        const unsigned index = (current[bit / 8] >> (8 - depth - bit % 8)) & ((1u << depth) - 1);
        if (index >= palette)
          throw std::runtime_error(
              fmt::format("palette index {} at pixel ({}, {}) is beyond the {} colours of its "
                          "PLTE",
                          index, p.x0 + u * p.dx, p.y0 + y * p.dy, palette));
      }
      std::swap(previous, current);
    }
  }
}

}  // namespace tof
