#include "tof/sensor/pipeline.h"

#include <algorithm>
#include <set>

#include <fmt/format.h>

#include "tof/core/channel_id.h"
#include "tof/core/channel_name.h"
#include "tof/core/error.h"
#include "tof/core/text.h"
#include "tof/core/channels.h"
#include "tof/render/sample_buffer.h"
#include "tof/scene/scene_keys.h"
#include "tof/sensor/plugin.h"
#include "tof/sensor/python_stages.h"
#include "tof/sensor/scene_code.h"

#include <filesystem>

namespace tof {

const std::vector<std::string>& default_stage_names() {
  static const std::vector<std::string> names = {"radiometry", "correlation", "shot_noise",
                                                 "read_noise", "saturation",  "demodulation"};
  return names;
}

std::vector<std::string> default_stage_names(const SceneDesc& scene) {
  std::vector<std::string> names = default_stage_names();
  // The default multipath estimator is the path tracer's sampled light, filtered.
  if (scene.sampling.bounces >= 1 && scene.sampling.indirect_estimator == IndirectEstimator::filtered)
    names.insert(std::find(names.begin(), names.end(), "correlation") + 1, "indirect_filter");
  return names;
}

namespace {

// Declared defaults, under the scene's [parameters], under the stage's own table.
StageParams resolve(const StageInfo& info, const SceneDesc& scene, const StageDesc* desc, size_t index) {
  StageParams params;
  std::vector<std::string> declared = {"plugin", "python"};  // handled by the pipeline
  for (const auto& p : info.parameters) {
    declared.push_back(p.name);
    double v = p.default_value;
    SourceLoc where{scene.path};
    if (auto it = scene.parameters.find(p.name);
        it != scene.parameters.end() && std::holds_alternative<double>(it->second)) {
      v = std::get<double>(it->second);
      where = scene.loc("parameters." + p.name);
    }
    if (desc)
      if (auto it = desc->values.find(p.name); it != desc->values.end()) {
        if (!std::holds_alternative<double>(it->second))
          throw InputError(desc->value_locations.at(p.name),
                           fmt::format("pipeline.{}.{} must be a number ({})", index, p.name, p.unit));
        v = std::get<double>(it->second);
        where = desc->value_locations.at(p.name);
      }
    if (v < p.min || v > p.max)
      throw InputError(where, fmt::format("{} of stage '{}' must be in [{:g}, {:g}] {}, got {:g}", p.name, info.name,
                                          p.min, p.max, p.unit, v));
    params.values[p.name] = v;
  }
  if (desc) params.loc = desc->loc;
  for (const auto& [name, meaning] : info.text_parameters) {
    declared.push_back(name);
    auto it = desc ? desc->values.find(name) : decltype(desc->values.end()){};
    if (!desc || it == desc->values.end())
      throw InputError(desc ? desc->loc : SourceLoc{scene.path},
                       fmt::format("stage '{}' needs {} = \"...\" ({})", info.name, name, meaning));
    if (!std::holds_alternative<std::string>(it->second))
      throw InputError(desc->value_locations.at(name), fmt::format("{} of stage '{}' must be text", name, info.name));
    params.texts[name] = std::get<std::string>(it->second);
  }
  for (const auto& [name, meaning] : info.optional_text_parameters) {
    declared.push_back(name);
    if (!desc) continue;
    auto it = desc->values.find(name);
    if (it == desc->values.end()) continue;
    if (!std::holds_alternative<std::string>(it->second))
      throw InputError(desc->value_locations.at(name), fmt::format("{} of stage '{}' must be text", name, info.name));
    params.texts[name] = std::get<std::string>(it->second);
  }
  for (const std::string& key : info.sensor_keys) {
    if (!is_sensor_key(key))
      throw InputError(desc ? desc->loc : SourceLoc{scene.path},
                       fmt::format("stage '{}' declares sensor key '{}', which [sensor] does not have (tofsim keys "
                                   "sensor lists them)",
                                   info.name, key));
    if (const auto value = sensor_number(scene.sensor, key)) params.sensor[key] = *value;
  }
  params.sensor_desc = &scene.sensor;
  params.scene_directory = scene.directory;
  params.width = scene.sensor.width;
  params.height = scene.sensor.height;
  if (desc)
    for (const auto& [key, loc] : desc->value_locations) params.value_locations.emplace(key, loc);
  if (info.takes_any_number) {
    for (const auto& [key, value] : scene.parameters)
      if (std::holds_alternative<double>(value)) params.values.emplace(key, std::get<double>(value));
    if (desc)
      for (const auto& [key, value] : desc->values)
        if (std::holds_alternative<double>(value)) params.values[key] = std::get<double>(value);
  }
  if (desc)
    for (const auto& [key, value] : desc->values)
      if (std::find(declared.begin(), declared.end(), key) == declared.end() &&
          !(info.takes_any_number && std::holds_alternative<double>(value)))
        throw InputError(desc->value_locations.at(key), fmt::format("stage '{}' has no parameter '{}'{}", info.name,
                                                                    key, did_you_mean(key, declared)));
  return params;
}

// Components of `name` among the wired channels (0 when absent); patterns such as
// "phase_<i>" stand for every phase image.
int channel_components(const std::set<std::string>& channels, const std::string& name, const SceneDesc& scene) {
  bool present = channels.count(name) > 0;
  const int images = scene.phase_images();
  for (const auto& c : channels) {
    if (present || !is_indexed_pattern(c)) continue;
    for (int i = 0; i < images && !present; ++i) present = name == indexed_name(c, size_t(i));
  }
  if (!present) return 0;
  const auto info = describe_channel(name);
  if (info && info->components == 0) return scene.transient ? scene.transient->bins : 1;  // per scene
  return info ? info->components : 1;
}

}  // namespace

namespace {

// A Python stage's module as a file beside the scene (module a.b: a/b.py or a/b/__init__.py);
// a module found elsewhere on Python's path is named, not hashed.
std::string python_module_file(const std::string& spec, const std::string& scene_directory) {
  std::string module = spec.substr(0, spec.find(':'));
  std::replace(module.begin(), module.end(), '.', '/');
  const std::filesystem::path base = std::filesystem::path(scene_directory) / module;
  std::error_code ec;
  for (const std::filesystem::path& candidate : {std::filesystem::path(base.string() + ".py"), base / "__init__.py"})
    if (std::filesystem::is_regular_file(candidate, ec)) return candidate.lexically_normal().string();
  return "python module " + spec.substr(0, spec.find(':'));
}

}  // namespace

namespace {

// The stages in the order they run, each with the table that configures it (none for a
// default stage the scene does not configure): the default pipeline's stages unless
// default_pipeline = false, the tables' own stages after them (a stage that must run before
// another just before it), the transient stage after the last sample stage.
std::vector<std::pair<std::string, const StageDesc*>> stage_order(const SceneDesc& scene,
                                                                  const StageRegistry& registry) {
  std::vector<std::pair<std::string, const StageDesc*>> order;
  std::set<size_t> used;
  if (scene.default_pipeline)
    for (const auto& name : default_stage_names(scene)) {
      const StageDesc* desc = nullptr;
      for (size_t i = 0; i < scene.pipeline.size(); ++i)
        if (scene.pipeline[i].stage == name && !used.count(i)) {
          desc = &scene.pipeline[i];
          used.insert(i);
          break;
        }
      order.push_back({name, desc});
    }
  for (size_t i = 0; i < scene.pipeline.size(); ++i) {
    if (used.count(i)) continue;
    // A stage that must run before another goes just before it (pixel_delay before correlation).
    const StageInfo* info = registry.find(scene.pipeline[i].stage);
    auto before =
        info && !info->runs_before.empty() && scene.default_pipeline
            ? std::find_if(order.begin(), order.end(), [&](const auto& o) { return o.first == info->runs_before; })
            : order.end();
    order.insert(before, {scene.pipeline[i].stage, &scene.pipeline[i]});
  }
  // [transient] adds its stage after the last sample stage (unless a table places it).
  const bool placed = std::any_of(order.begin(), order.end(), [](const auto& o) { return o.first == "transient"; });
  if (scene.transient && !placed) {
    auto at = order.begin();
    for (auto it = order.begin(); it != order.end(); ++it)
      if (const StageInfo* info = registry.find(it->first); info && info->kind == StageKind::sample) at = it + 1;
    order.insert(at, {"transient", nullptr});
  }

  return order;
}

// The tap chain after one more pixel stage: noise is added in electrons before the first
// digitising stage; gains and offsets compose; rounding to whole units adds 1/12 of the unit
// squared.
void add_to_tap_chain(TapChain& chain, const TapModel& m) {
  chain.variance_per_electron += m.variance_per_electron;
  chain.variance_e2 += m.variance_e2;
  chain.quantisation_variance *= m.gain * m.gain;
  chain.gain *= m.gain;
  chain.offset = m.gain * chain.offset + m.offset;
  chain.digitised |= m.digitises;
  if (m.quantised) chain.quantisation_variance += 1.0 / 12.0;
}

}  // namespace

bool Pipeline::load_scene_code(const SceneDesc& scene, StageRegistry& registry) {
  // Plugins and Python stages first: their stages join the registry before any name is looked up.
  bool skipped = false;
  for (const StageDesc& d : scene.pipeline)
    if (auto it = d.values.find("python"); it != d.values.end()) {
      const std::string& spec = std::get<std::string>(it->second);
      input_files_.push_back(python_module_file(spec, scene.directory));
      if (approve_scene_code("Python code", spec, d.value_locations.at("python")))
        load_python_stage(spec, scene.directory, d.value_locations.at("python"), registry);
      else
        skipped = true;
    }
  for (const StageDesc& d : scene.pipeline) {
    auto it = d.values.find("plugin");
    if (it == d.values.end()) continue;
    const auto* path = std::get_if<std::string>(&it->second);
    if (!path) throw InputError(d.value_locations.at("plugin"), "plugin must be a path to a shared library");
    const std::filesystem::path p(*path);
    const std::filesystem::path file = p.is_absolute() ? p : std::filesystem::path(scene.directory) / p;
    input_files_.push_back(file.lexically_normal().string());
    if (approve_scene_code("native code", *path, d.value_locations.at("plugin")))
      load_stage_plugin(file.string(), d.value_locations.at("plugin"), registry);
    else
      skipped = true;
  }
  return skipped;
}

// What the stages so far provide while the pipeline is built: the gathering's per-sample
// values and the ground truth's channels, then what each stage writes.
struct Pipeline::Wiring {
  const SceneDesc& scene;
  std::set<std::string> sample_values, channels;
  bool undeclared_channels = false;  // a stage before may have added any channel
  bool unloaded_stages = false;      // validate left out a scene's code: what it writes is unknown

  explicit Wiring(const SceneDesc& s) : scene(s) {
    for (const SampleValueInfo& v : gathered_sample_values()) sample_values.insert(v.name);
    channels.insert(ground_truth_channels().begin(), ground_truth_channels().end());
    // The sampled paths' light, which the gathering keeps apart for a stage that reads it.
    for (const std::string& c : sampled_light_channels(s)) channels.insert(c);
  }
  SourceLoc where(const StageDesc* desc) const { return desc ? desc->loc : SourceLoc{scene.path}; }
  // Every value a stage reads is one an earlier stage (or the gathering) writes.
  void check_reads(const StageInfo& info, const StageDesc* desc) const {
    if (unloaded_stages) return;
    const auto& available = info.kind == StageKind::sample ? sample_values : channels;
    for (const auto& r : info.reads)
      if (!available.count(r))
        throw InputError(where(desc),
                         fmt::format("stage '{}' reads '{}', which no earlier stage writes", info.name, r));
  }
  // Where a stage declares what it writes, the names are checked: they become file names.
  void check_names(const std::vector<std::string>& writes, const StageDesc* desc, const std::string& name) const {
    for (const std::string& w : writes)
      if (const std::string problem = channel_name_problem(w); !problem.empty()) {
        SourceLoc at = where(desc);
        if (desc)
          for (const char* key : {"output", "writes"})
            if (auto it = desc->value_locations.find(key); it != desc->value_locations.end()) at = it->second;
        throw InputError(at, fmt::format("stage '{}': {}", name, problem));
      }
  }
};

Pipeline::Pipeline(const SceneDesc& scene, StageRegistry& registry) {
  const bool code_left_out = load_scene_code(scene, registry);
  Wiring wiring(scene);
  for (const auto& [name, desc] : stage_order(scene, registry)) {
    // validate loads no code: a table that loads it, or names a stage no loaded code registers
    // (a plugin's), is left out, and the stages after it are not held to what it writes.
    if (code_left_out && desc &&
        (desc->values.count("python") || desc->values.count("plugin") || !registry.find(name))) {
      wiring.unloaded_stages = wiring.undeclared_channels = true;
      continue;
    }
    const StageInfo& info = registered(registry, name, wiring.where(desc));
    const StageParams params = resolve(info, scene, desc, desc ? size_t(desc - scene.pipeline.data()) : 0);
    for (const std::string& key : info.file_parameters)
      if (params.has_text(key)) {
        const std::filesystem::path file(params.text(key));
        input_files_.push_back(
            (file.is_absolute() ? file : std::filesystem::path(scene.directory) / file).lexically_normal().string());
      }
    if (!info.runs_before.empty() && std::find(names_.begin(), names_.end(), info.runs_before) != names_.end())
      throw InputError(wiring.where(desc), fmt::format("stage '{}' must come before '{}'", name, info.runs_before));
    if (info.check) info.check(scene, wiring.where(desc));
    wiring.check_reads(info, desc);
    if (info.kind == StageKind::sample)
      add_sample_stage(info, params, desc, wiring, registry);
    else
      add_pixel_stage(info, params, desc, wiring, registry);
    names_.push_back(name);
    if (info.kind == StageKind::pixel &&
        std::find(info.reads.begin(), info.reads.end(), channel::sampled_tap_a.pattern) != info.reads.end())
      keeps_sampled_light_apart_ = true;
  }
  if (keeps_sampled_light_apart_)
    for (const std::string& c : sampled_light_channels(scene)) record_written(c);
}

std::vector<std::string> sampled_light_channels(const SceneDesc& scene) {
  std::vector<std::string> out = {channel::sampled_tap_a.pattern, channel::sampled_tap_b.pattern};
  if (scene.transient) out.push_back(channel::sampled_transient.name);
  return out;
}

// The stage registered as `name`, or a located error with the names there are.
const StageInfo& Pipeline::registered(const StageRegistry& registry, const std::string& name, const SourceLoc& where) {
  if (const StageInfo* info = registry.find(name)) return *info;
  std::vector<std::string> known;
  for (const StageInfo* s : registry.all()) known.push_back(s->name);
  throw InputError(where,
                   fmt::format("unknown stage '{}'{}; `tofsim stages` lists them", name, did_you_mean(name, known)));
}

void Pipeline::add_sample_stage(const StageInfo& info, const StageParams& params, const StageDesc* desc, Wiring& wiring,
                                const StageRegistry& registry) {
  for (const auto& r : info.reads)
    if (auto field = SampleFields::named(r)) sample_fields_.add(*field);
  if (!pixel_.empty())
    throw InputError(wiring.where(desc),
                     fmt::format("sample stage '{}' comes after a pixel stage: sample stages see the gathered "
                                 "samples and run first",
                                 info.name));
  wiring.check_names(info.writes, desc, info.name);
  sample_.push_back(registry.make_sample(info.name, params));
  for (const auto& w : info.writes) {
    // Taps (and the transient) leave the sample stages as channels.
    const bool channel = w == channel::tap_a.pattern || w == channel::tap_b.pattern || w == channel::transient.name;
    (channel ? wiring.channels : wiring.sample_values).insert(w);
    if (channel) record_written(w);
  }
}

void Pipeline::add_pixel_stage(const StageInfo& info, const StageParams& params, const StageDesc* desc, Wiring& wiring,
                               const StageRegistry& registry) {
  const std::vector<std::string> writes = info.writes_of ? info.writes_of(params) : info.writes;
  wiring.check_names(writes, desc, info.name);
  pixel_.push_back(registry.make_pixel(info.name, params));
  if (info.tap_model) add_to_tap_chain(tap_chain_, info.tap_model(params, wiring.scene));
  if (!wiring.undeclared_channels)
    pixel_.back()->check_inputs(
        [&](const std::string& c) { return channel_components(wiring.channels, c, wiring.scene); });
  wiring.undeclared_channels |= info.adds_undeclared_channels;
  for (const auto& w : writes) {
    wiring.channels.insert(w);
    record_written(w);
  }
}

void Pipeline::record_written(const std::string& channel) {
  if (std::find(written_channels_.begin(), written_channels_.end(), channel) == written_channels_.end())
    written_channels_.push_back(channel);
}

}  // namespace tof
