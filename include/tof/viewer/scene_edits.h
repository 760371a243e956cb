#pragma once
// The viewer's edits to a scene: `--set`-style overrides on the scene file, so that every
// edit is checked exactly like a value written in the file, and saving writes a scene file
// that `tofsim render` reads.
#include <string>
#include <vector>

#include "tof/scene/scene_desc.h"

namespace tof {

class SceneEdits {
 public:
  explicit SceneEdits(std::string scene_path, std::vector<Override> initial = {});

  const std::string& scene_path() const { return path_; }
  // One override per key, in the order keys were first edited, latest value.
  const std::vector<Override>& overrides() const { return overrides_; }
  void set(const std::string& key, const std::string& toml_value);
  // Back to a state known to be good (after an edit the scene refused).
  void restore(std::vector<Override> overrides) { overrides_ = std::move(overrides); }

  // The scene with the edits; throws InputError like parse_scene_file.
  SceneDesc scene() const;
  // Writes the edited scene file to `target_path`, atomically; paths inside it are rewritten
  // for its folder. Throws InputError for a scene that does not parse, RuntimeError when the
  // file cannot be written.
  void save(const std::string& target_path) const;

 private:
  std::string path_;
  std::vector<Override> overrides_;
};

// TOML values for edits.
std::string toml_number(double v);
std::string toml_vector(const Vec3d& v);
std::string toml_axis_angle(const AxisAngle& a);
// `keys` with `key` inserted in time order (replacing a key at the same time), as a TOML
// array of inline tables for object.N.keys or camera.keys.
std::string toml_keys_with(std::vector<PoseKey> keys, const PoseKey& key);

}  // namespace tof
