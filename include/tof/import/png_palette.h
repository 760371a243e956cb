#pragma once
// A palette PNG's pixels index its PLTE: stb_image looks indices beyond the palette up in
// memory it never filled, so such a file gave different texels from run to run. This reads
// the indices themselves (inflate, unfilter, every Adam7 pass) and says which is out of range.
#include <string>

namespace tof {

// Throws std::runtime_error when `bytes` is a palette PNG (colour type 3) with an index at or
// beyond its palette's length, or whose image data cannot be read; other files pass untouched.
void check_png_palette_indices(const std::string& bytes);

}  // namespace tof
