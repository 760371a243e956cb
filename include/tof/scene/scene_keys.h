#pragma once
// The scene tables' keys as documentation and as meta.json: `tofsim keys` and the key tables
// of docs/scene-format.md, generated from the lists the reader uses ([sensor], [sampling],
// [sequence], [transient]).
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "tof/scene/scene_desc.h"

namespace tof {

// The tables with a key list, in the docs' order.
const std::vector<std::string>& described_tables();
// One table's keys (`table` from described_tables(); throws InputError otherwise): plain text,
// or the Markdown table of docs/scene-format.md.
std::string describe_keys_text(const std::string& table);
std::string describe_keys_markdown(const std::string& table);

// A key's documentation from its table's list (Markdown backticks removed), for tooltips:
// nothing for a table without a list or a key not in it.
struct KeyDoc {
  std::string unit, default_text, range_text, meaning;
};
std::optional<KeyDoc> describe_key(const std::string& table, const std::string& key);

// The [[object]] table's own keys (not its material's), for did-you-mean.
std::vector<std::string> object_key_names();

// Whether `key` is a [sensor] key (of any kind).
bool is_sensor_key(const std::string& key);
// A plain [sensor] number, integer or boolean (as 0 or 1) by its key name; nothing for other
// keys (words, lists, groups, unknown names).
std::optional<double> sensor_number(const SensorDesc& s, const std::string& key);

// Light paths traced from each camera-ray hit: sampling.indirect_samples where the scene gives
// it, else the default for its estimator and bounces, chosen so that the `filtered` estimator
// meets its noise and bias targets on a room (docs/physics.md, "Multipath at dataset scale"):
// 24 for one bounce, 48 for more; 16 for `path_traced` (its bytes as before) and without bounces.
int indirect_samples_used(const SamplingDesc& s);

// The plain keys of each table into meta.json's scene object, as the lists say.
void write_plain_sensor_keys(const SensorDesc& s, nlohmann::json& out);
void write_plain_sampling_keys(const SamplingDesc& s, nlohmann::json& out);
void write_plain_sequence_keys(const SequenceDesc& s, nlohmann::json& out);
void write_plain_transient_keys(const TransientDesc& t, nlohmann::json& out);
void write_plain_exposure_keys(const ExposureDesc& e, nlohmann::json& out);
void write_plain_camera_keys(const CameraDesc& c, nlohmann::json& out);
void write_plain_light_keys(const LightDesc& l, nlohmann::json& out);
void write_plain_object_keys(const ObjectDesc& o, nlohmann::json& out);

}  // namespace tof
