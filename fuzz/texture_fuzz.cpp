// Fuzzes texture decoding (stb_image and tofsim's palette check): any bytes become a texture
// of width x height reflectivities in [0, 1], or a std::runtime_error; nothing else may happen.
// The first byte picks the colour factor, so that the conversion runs with several.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "tof/import/texture_image.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const float f = float(data[0]) / 255.0f;
  const std::string bytes(reinterpret_cast<const char*>(data + 1), size - 1);
  try {
    const tof::Texture t = tof::texture_from_encoded(bytes, {f, 1.0f - f, 0.5f});
    if (!t.reflectivity || t.reflectivity->size() != size_t(t.width) * size_t(t.height)) __builtin_trap();
    for (float r : *t.reflectivity)
      if (!(r >= 0.0f && r <= 1.0f)) __builtin_trap();
  } catch (const std::runtime_error&) {}
  return 0;
}
