#pragma once
// meta.json: what a dataset's reader needs to interpret its files without the scene.
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "tof/io/format.h"
#include "tof/render/camera.h"
#include "tof/scene/scene_desc.h"

namespace tof {

// What the object_id and part_id channels' numbers name (meta.json "objects"): a scene object
// and each part (a model file's mesh node or Shape) it holds, with its material.
struct PartName {
  int id = 0;
  std::string name, material;
};
struct ObjectName {
  std::string name;
  std::vector<PartName> parts;  // by id
};

struct RunInfo {
  uint64_t seed = 0;
  std::vector<std::string> channels;     // the channels written
  std::string phase_unit = "electrons";  // "DN" when an ADC stage ran
  std::vector<std::string> formats = {"npy"};
  // The formats' options that differ from their defaults, "FORMAT.KEY" -> VALUE.
  std::map<std::string, std::string> format_options;
  // Every other file the run reads (Simulator::input_files): hashed into its identity.
  std::vector<std::string> input_files;
  // The camera's path (Simulator::camera_to_world): each frame and exposure entry of meta.json
  // then carries its pose. Empty: the entries carry none.
  CameraPath camera_to_world;
  // The scene's objects in object_id order (Simulator::object_names); empty: no "objects".
  std::vector<ObjectName> objects;
  // The pipeline's stages in the order they run (Pipeline::names), and how many frames' light
  // paths every frame's sampled light pools (Simulator::pooled_frames; 0: none). Empty: no "stages".
  std::vector<std::string> stages;
  int pooled_frames = 0;
};

// The resolved scene with every default filled in.
nlohmann::json scene_to_json(const SceneDesc& scene);

// meta.json; without its `frames` list when `with_frames` is false (a long sequence's list is
// written by write_meta_file, frame by frame).
nlohmann::json make_meta(const SceneDesc& scene, const Intrinsics& intrinsics, const RunInfo& run,
                         bool with_frames = true);

// One entry of meta.json's `frames`: its times, exposures and, with `camera`, the camera's
// pose at gt_time_s and at each exposure's middle (and each temporal sample's, when there are
// several).
nlohmann::json frame_meta(const SceneDesc& scene, int frame_index, uint64_t seed, const CameraPath& camera = {});

// meta.json's text: JSON indented by two, with lists of numbers (and a matrix's rows) on one
// line each, and a final newline.
std::string meta_text(const nlohmann::json& meta);

// Writes meta.json to `path` atomically, streaming the frame list so that memory stays
// bounded for any sequence length; the bytes are those of meta_text(make_meta(...)).
// `head` is make_meta(scene, intrinsics, run, false), built once per run (it hashes the model
// files).
void write_meta_file(const std::string& path, const nlohmann::json& head, const SceneDesc& scene, uint64_t seed,
                     const CameraPath& camera = {});

// Reads a meta.json without its frame list (which may be long); throws RuntimeError when the
// file cannot be read or parsed.
nlohmann::json read_meta_head(const std::string& path);

}  // namespace tof
