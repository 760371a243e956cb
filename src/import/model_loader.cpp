#include <set>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <spdlog/spdlog.h>

#include "tof/core/error.h"
#include "tof/core/text.h"
#include "tof/import/model_loader.h"
#include "isolated_import.h"
#include "model_screen.h"

namespace tof {

size_t Model::triangle_count() const {
  size_t n = static_mesh.triangle_count();
  for (const auto& p : parts) n += p.triangle_count();
  return n;
}

bool is_vrml(const std::string& path) {
  const std::string name = to_lower(std::filesystem::path(path).filename().string());
  auto ends_with = [&](const std::string& suffix) {
    return name.size() >= suffix.size() && name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0;
  };
  if (ends_with(".wrl") || ends_with(".wrz") || ends_with(".wrl.gz") || ends_with(".vrml")) return true;
  // Contents decide for odd names: a gzip stream or a #VRML header.
  char head[6] = {};
  std::ifstream in(path, std::ios::binary);
  in.read(head, sizeof head);
  return (static_cast<unsigned char>(head[0]) == 0x1f && static_cast<unsigned char>(head[1]) == 0x8b) ||
         std::string(head, 5) == "#VRML";
}

namespace {

// What a loader finds wrong with the meshes a file gave (Mesh::check: indices out of range,
// counts that do not match) is the file's fault: an InputError naming it.
template <class Fn>
Model as_input_error(const std::string& path, Fn&& load) {
  try {
    return load();
  } catch (const RuntimeError& e) {
    std::string message = e.what();
    if (message.rfind(path + ": ", 0) == 0) message = message.substr(path.size() + 2);
    throw InputError(SourceLoc{path}, message);
  }
}

}  // namespace

namespace {

// Prints what the file holds that tofsim does not use, once per load: nothing is dropped silently.
Model with_notes_printed(const std::string& path, Model model) {
  for (const std::string& note : model.notes) spdlog::warn("{}: {}", path, note);
  return model;
}

}  // namespace

void check_texel_budget(const Model& model, const std::string& path) {
  std::set<const std::vector<float>*> seen;
  double texels = 0;
  auto add = [&](const Mesh& mesh) {
    for (const Texture& t : mesh.textures)
      if (t.reflectivity && seen.insert(t.reflectivity.get()).second) texels += double(t.reflectivity->size());
  };
  add(model.static_mesh);
  for (const Mesh& part : model.parts) add(part);
  if (texels > double(1 << 28))
    throw InputError(SourceLoc{path}, fmt::format("the file's textures hold {:.3g} texels in all, more than 2^28 (1 "
                                                  "GiB as reflectivity)",
                                                  texels));
}

Model load_model(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw InputError(SourceLoc{path}, "no such file");
  if (std::filesystem::is_directory(path, ec)) throw InputError(SourceLoc{path}, "is a directory, not a model file");
  if (!std::filesystem::is_regular_file(path, ec))  // a FIFO or a device would block the reader
    throw InputError(SourceLoc{path}, "is not a regular file");
  const ImportLimits limits = import_limits();
  if (is_vrml(path))
    return with_notes_printed(
        path, import_isolated(
                  path, "Coin3D VRML", [&] { return as_input_error(path, [&] { return load_vrml_model(path); }); },
                  [&] { screen_model_file(path); }, limits));
  // The screen runs while the child reads; a finding stops the child (a cut-off PLY header
  // makes Assimp spin for ever).
  return with_notes_printed(
      path, import_isolated(
                path, "Assimp", [&] { return as_input_error(path, [&] { return load_assimp_model(path); }); },
                [&] { screen_model_file(path); }, limits));
}

Mesh load_mesh(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw InputError(SourceLoc{path}, "no such file");
  return is_vrml(path) ? load_vrml(path) : load_with_assimp(path);
}

}  // namespace tof
