#pragma once
// A Model's meshes as bytes, to hand a model read in an isolated importer process back to
// tofsim (isolated_import.h). Both ends are the same binary, so values are written as they
// lie in memory, straight from and into the meshes' arrays (no intermediate copy: at a
// million triangles every extra page touched shows); the reader still checks every count
// against the bytes it has.
#include <functional>
#include <string_view>

#include "tof/import/model_loader.h"

namespace tof {

// Writes the meshes of `model` (static mesh and parts) to file descriptor `fd`; its
// animation is not data and stays behind. Returns false when a write fails.
bool write_meshes(int fd, const Model& model);
// The inverse, pulling the bytes write_meshes wrote from `take(to, n)`, which fills `to` with
// the next n bytes or throws; arrays are read straight into the meshes. Throws RuntimeError
// on bytes write_meshes did not write.
Model read_meshes(const std::function<void(void* to, size_t n)>& take);
// The same from bytes in memory.
Model read_meshes(std::string_view bytes);

}  // namespace tof
