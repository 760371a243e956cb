#pragma once
// Model files to meshes. Errors are InputError located in the model file where the reader
// says where (VRML), else naming the file.
#include <string>

#include "tof/scene/mesh.h"

namespace tof {

// VRML97 (.wrl, .wrz, gzipped or not) through Coin3D, headless. All shapes of the file are
// merged into one mesh in the file's root frame, with its transforms applied.
Mesh load_vrml(const std::string& path);

// Any format Assimp imports (OBJ, PLY, STL, glTF/GLB, OFF, DAE, X3D, FBX, 3DS, ...), node
// transforms applied.
Mesh load_with_assimp(const std::string& path);

// Chooses the reader from the file's contents (a #VRML header, or gzip) and extension.
Mesh load_model(const std::string& path);

// The whole file, transparently gunzipped when it is gzip-compressed.
std::string read_maybe_gzipped(const std::string& path);

}  // namespace tof
