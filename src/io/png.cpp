#include "tof/io/png.h"

#include <png.h>

#include <csetjmp>

#include "tof/core/error.h"

namespace tof {
namespace {

void append(png_structp png, png_bytep data, png_size_t length) {
  static_cast<std::string*>(png_get_io_ptr(png))->append(reinterpret_cast<const char*>(data), length);
}

std::string encode(int width, int height, int colour_type, int bit_depth, const uint8_t* rows, size_t row_bytes) {
  std::string out;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!info) {
    png_destroy_write_struct(&png, nullptr);
    throw RuntimeError("cannot encode a PNG file: out of memory");
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    throw RuntimeError("cannot encode a PNG file");
  }
  png_set_write_fn(png, &out, append, nullptr);
  png_set_IHDR(png, info, png_uint_32(width), png_uint_32(height), bit_depth, colour_type, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  // Fast over small: zlib level 1 and one cheap filter (Sub, which suits smooth images) write
  // several times faster than the defaults, so that export keeps up with rendering.
  png_set_compression_level(png, 1);
  png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_SUB);
  png_write_info(png, info);
  if (bit_depth == 16) png_set_swap(png);  // PNG stores 16-bit samples big-endian
  for (int y = 0; y < height; ++y) png_write_row(png, const_cast<png_bytep>(rows + size_t(y) * row_bytes));
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return out;
}

}  // namespace

std::string encode_png_gray16(int width, int height, const std::vector<uint16_t>& pixels) {
  return encode(width, height, PNG_COLOR_TYPE_GRAY, 16, reinterpret_cast<const uint8_t*>(pixels.data()),
                size_t(width) * 2);
}

std::string encode_png_rgb8(int width, int height, const std::vector<uint8_t>& pixels) {
  return encode(width, height, PNG_COLOR_TYPE_RGB, 8, pixels.data(), size_t(width) * 3);
}

}  // namespace tof
