#include "tof/io/run_identity.h"

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>

#include <fmt/format.h>

#include "tof/core/content_hash.h"

namespace tof {
namespace {

using nlohmann::json;

std::string show(const json& value) {
  std::string text = value.dump();
  return text.size() > 80 ? text.substr(0, 77) + "..." : text;
}

void walk(const json& a, const json& b, const std::string& path, std::optional<std::string>& found) {
  if (found) return;
  const std::string here = path.empty() ? "meta.json" : path;
  if (a.type() != b.type() && !(a.is_number() && b.is_number())) {
    found = fmt::format("{}: {} in the folder, {} now", here, show(a), show(b));
    return;
  }
  if (a.is_object()) {
    // At the top, what the user changed comes first: the scene's keys, then the seed, the
    // run's files; derived values (intrinsics, units) last.
    std::vector<std::string> keys;
    if (path.empty())
      for (const char* first : {"scene", "seed", "run"})
        if (a.contains(first)) keys.push_back(first);
    for (const auto& [key, value] : a.items())
      if (std::find(keys.begin(), keys.end(), key) == keys.end()) keys.push_back(key);
    for (const auto& key : keys) {
      const std::string child = path.empty() ? key : path + "." + key;
      if (!b.contains(key))
        found = fmt::format("{}: {} in the folder, absent now", child, show(a.at(key)));
      else
        walk(a.at(key), b.at(key), child, found);
      if (found) return;
    }
    for (const auto& [key, value] : b.items())
      if (!a.contains(key)) {
        found = fmt::format("{}: absent in the folder, {} now", path.empty() ? key : path + "." + key, show(value));
        return;
      }
    return;
  }
  if (a.is_array()) {
    auto scalars = [](const json& list) {
      return std::all_of(list.begin(), list.end(), [](const json& v) { return v.is_primitive(); });
    };
    if (scalars(a) && scalars(b)) {  // lists of names or numbers read best whole
      if (a != b) found = fmt::format("{}: {} in the folder, {} now", here, show(a), show(b));
      return;
    }
    for (size_t i = 0; i < std::min(a.size(), b.size()); ++i) {
      walk(a[i], b[i], fmt::format("{}.{}", path, i), found);
      if (found) return;
    }
    if (a.size() != b.size()) found = fmt::format("{}: {} in the folder, {} now", here, show(a), show(b));
    return;
  }
  if (a != b) found = fmt::format("{}: {} in the folder, {} now", here, show(a), show(b));
}

// A file's size and content hash, under the name the user gave it (`file`).
json fingerprint(const std::string& file, const std::string& path) {
  std::error_code ec;
  const bool regular = std::filesystem::is_regular_file(path, ec);
  const auto bytes = regular ? std::filesystem::file_size(path, ec) : 0;
  const auto hash = file_content_hash(path);
  return {{"file", file},
          {"bytes", ec ? 0 : uint64_t(bytes)},
          {"content_hash", hash ? fmt::format("{:016x}", *hash) : "unreadable"}};
}

}  // namespace

json model_fingerprints(const SceneDesc& scene) {
  json out = json::array();
  for (const ObjectDesc& o : scene.objects) {
    if (o.shape != BuiltinShape::none) continue;
    json entry = fingerprint(o.file, o.resolved_file);
    entry["object"] = o.name;
    out.push_back(std::move(entry));
  }
  return out;
}

json file_fingerprints(const std::vector<std::string>& files) {
  json out = json::array();
  for (const std::string& file : files) out.push_back(fingerprint(file, file));
  return out;
}

json run_identity(const json& meta) {
  json identity = meta;
  identity.erase("tofsim_version");  // a release that renders the same bytes continues a run
  identity.erase("frames");          // derived from the scene and the seed
  identity.erase("objects");         // the models' names, which "run" fingerprints
  identity.erase("stages");          // derived from the scene (its pipeline tables and sampling)
  identity.erase("pooled_frames");   // derived from the scene
  identity.erase("formats");         // as given; "run" holds them as a set
  identity.erase("channels");        // described for readers; "run" holds them as a set
  if (identity.contains("run") && identity["run"].is_object())
    identity["run"].erase("overrides");  // their effect is in "scene"
  return identity;
}

std::optional<std::string> first_difference(const json& recorded, const json& now) {
  // Keys that other keys imply (the focal length and aperture follow from the field of view
  // when not given) are compared last: a different resolution is named as that, not as the
  // focal length it implies.
  auto without_derived = [](json j) {
    if (j.contains("scene") && j["scene"].contains("sensor"))
      for (const char* key : {"focal_length_mm", "aperture_mm"}) j["scene"]["sensor"].erase(key);
    return j;
  };
  std::optional<std::string> found;
  walk(without_derived(recorded), without_derived(now), "", found);
  if (!found) walk(recorded, now, "", found);
  return found;
}

}  // namespace tof
