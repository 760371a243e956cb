// Fuzzes the scene reader: any bytes either parse into a scene or are an InputError with a
// location; nothing else may happen (no crash, no other exception, no undefined behaviour).
#include <cstddef>
#include <cstdint>
#include <string>

#include "tof/core/error.h"
#include "tof/scene/scene_desc.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    tof::SceneDesc scene = tof::parse_scene_text(text, "fuzz.toml");
    // What a parsed scene promises: the defaults are filled in, the lights are at most 16.
    if (scene.lights.empty() || scene.lights.size() > 16 || scene.objects.empty()) __builtin_trap();
  } catch (const tof::InputError&) {}
  return 0;
}
