#pragma once
// PNG encoding into memory (libpng), for the png16 and preview formats.
#include <cstdint>
#include <string>
#include <vector>

namespace tof {

// Grey, 16 bits per pixel, rows top to bottom.
std::string encode_png_gray16(int width, int height, const std::vector<uint16_t>& pixels);
// RGB, 8 bits per channel, interleaved, rows top to bottom.
std::string encode_png_rgb8(int width, int height, const std::vector<uint8_t>& pixels);

}  // namespace tof
