#include "tof/io/meta.h"

#include "tof/scene/scene_keys.h"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>

#include <fmt/format.h>

#include "tof/core/error.h"
#include "tof/core/file_bytes.h"
#include "tof/core/json_depth.h"
#include "tof/io/atomic_file.h"
#include "tof/core/channels.h"
#include "tof/io/run_identity.h"
#include "tof/sensor/schedule.h"

namespace tof {
namespace {

using nlohmann::json;

json axis_angle(const AxisAngle& a) { return {{"axis", a.axis}, {"angle_deg", a.angle_deg}}; }

json keys_json(const std::vector<PoseKey>& keys) {
  json out = json::array();
  for (const auto& k : keys) {
    json j = {{"time_s", k.time_s}};
    if (k.position) j["position"] = *k.position;
    if (k.orientation) j["orientation"] = axis_angle(*k.orientation);
    if (k.scale) j["scale"] = *k.scale;
    if (k.look_at) j["look_at"] = *k.look_at;
    if (k.up) j["up"] = *k.up;
    out.push_back(j);
  }
  return out;
}

json value_json(const ParameterValue& v) {
  return std::visit([](const auto& x) { return json(x); }, v);
}

}  // namespace

namespace {

// The [sensor] table as the scene resolved it.
json sensor_json(const SensorDesc& s) {
  json sensor = {{"resolution", {s.width, s.height}}, {"distortion", s.distortion}};
  write_plain_sensor_keys(s, sensor);  // the keys the sensor key list declares with their member
  if (s.fx) {
    sensor["fx"] = *s.fx;
    sensor["fy"] = *s.fy;
  } else if (!s.fx_from_focal_length) {  // else focal_length_mm / pixel_pitch_um define them
    sensor["fov_deg"] = s.fov_deg;
  }
  if (!s.correlation_table.empty()) sensor["correlation_table"] = s.correlation_table;
  if (!s.preset.empty()) sensor["preset"] = s.preset;
  // Keys a scene without them does not write (its meta.json bytes stay).
  if (!s.correlation_harmonics.empty()) sensor["correlation_harmonics"] = s.correlation_harmonics;
  if (s.light_rise_time_s > 0) sensor["light_rise_time_s"] = s.light_rise_time_s;
  if (s.light_fall_time_s > 0) sensor["light_fall_time_s"] = s.light_fall_time_s;
  if (s.bandpass_width_nm > 0) {
    sensor["bandpass_centre_nm"] = s.bandpass_centre_nm > 0 ? s.bandpass_centre_nm : s.wavelength_nm;
    sensor["bandpass_width_nm"] = s.bandpass_width_nm;
    sensor["bandpass_transmission"] = s.bandpass_transmission;
  }
  if (!s.ambient_spectrum_nm.empty()) {
    sensor["ambient_spectrum_nm"] = s.ambient_spectrum_nm;
    sensor["ambient_spectrum_w_m2_nm"] = s.ambient_spectrum_w_m2_nm;
  }
  if (s.ambient_blackbody_k > 0) {
    sensor["ambient_blackbody_k"] = s.ambient_blackbody_k;
    sensor["ambient_total_w_m2"] = s.ambient_total_w_m2;
  }
  if (!s.modulation_frequencies_hz.empty()) sensor["modulation_frequencies_hz"] = s.modulation_frequencies_hz;
  if (s.cx) sensor["cx"] = *s.cx;
  if (s.cy) sensor["cy"] = *s.cy;
  return sensor;
}

json camera_json(const CameraDesc& c) {
  json camera = {{"keys", keys_json(c.keys)}};
  write_plain_camera_keys(c, camera);  // position, up, interpolation, rotation_interpolation, loop
  if (c.from_model) camera["from_model"] = {{"object", c.from_model->object}, {"name", c.from_model->name}};
  if (c.orientation)
    camera["orientation"] = axis_angle(*c.orientation);
  else
    camera["look_at"] = c.look_at;
  return camera;
}

// One illuminator (an extended emitter's points each on their own).
json light_json(const LightDesc& l) {
  json keys = json::array();
  for (const auto& k : l.keys)
    keys.push_back({{"time_s", k.time_s}, {l.world() ? "position" : "offset", k.position.value_or(l.offset)}});
  json j = {{l.world() ? "position" : "offset", l.offset}, {"keys", keys}};
  // power_w, interpolation, loop; frame for a world light, cone_deg and power_w_per_intensity where
  // given, emitter_radius_m on an extended emitter's points.
  write_plain_light_keys(l, j);
  // A light of a model file: its place at time 0 above, the file's light here.
  if (l.from_model) j["from_model"] = {{"object", l.from_model->object}, {"name", l.from_model_light}};
  if (l.emitter_of >= 0) j["emitter_of"] = l.emitter_of;  // one point of an extended emitter
  if (l.direction) j["direction"] = *l.direction;
  if (l.up) j["up"] = *l.up;
  if (l.profile) {
    j["profile_theta_deg"] = l.profile_theta_deg;
    if (!l.profile_phi_deg.empty()) j["profile_phi_deg"] = l.profile_phi_deg;
    if (!l.profile_file.empty())
      j["profile_file"] = l.profile_file;
    else
      j["profile"] = l.profile_values;  // row-major [theta][phi]
  }
  return j;
}

json object_json(const ObjectDesc& o) {
  json j = {
      {"name", o.name}, {"orientation", axis_angle(o.orientation)}, {"scale", o.scale}, {"keys", keys_json(o.keys)}};
  write_plain_object_keys(o, j);  // position, nir_reflectivity where given, interpolation, rotation_interpolation, loop
  if (o.shape == BuiltinShape::none)
    j["file"] = o.file;
  else
    j["shape"] = word_of(o.shape);
  if (o.shape == BuiltinShape::plane) j["size"] = {o.size[0], o.size[1]};
  if (o.shape == BuiltinShape::box) j["size"] = o.size;
  if (o.shape == BuiltinShape::sphere) j["radius"] = o.radius;
  // Materials only where a scene uses them: a scene without them keeps its meta.json bytes.
  if (o.material != "diffuse") j["material"] = o.material;
  for (const auto& [key, value] : o.material_parameters) j[key] = value;
  return j;
}

json sampling_json(const SamplingDesc& s) {
  const char* weights = word_of(s.weights);
  json sampling = {{"weights", weights}};
  write_plain_sampling_keys(s, sampling);
  if (!s.weight_matrix.empty()) sampling["weight_matrix"] = s.weight_matrix;
  if (s.bounces > 0) {  // as materials: only where used
    sampling["bounces"] = s.bounces;
    sampling["indirect_samples"] = indirect_samples_used(s);
    sampling["indirect_estimator"] = word_of(s.indirect_estimator);
    if (s.indirect_estimator == IndirectEstimator::filtered) sampling["pool_still_paths"] = s.pool_still_paths;
  }
  if (s.renderer != "embree") sampling["renderer"] = s.renderer;
  return sampling;
}

}  // namespace

json scene_to_json(const SceneDesc& d) {
  json lights = json::array();
  for (const auto& l : d.lights) lights.push_back(light_json(l));
  json objects = json::array();
  for (const auto& o : d.objects) objects.push_back(object_json(o));
  json pipeline = json::array();
  for (const auto& st : d.pipeline) {
    json j = {{"stage", st.stage}};
    for (const auto& [k, v] : st.values) j[k] = value_json(v);
    pipeline.push_back(j);
  }
  const json sensor = sensor_json(d.sensor), camera = camera_json(d.camera), sampling = sampling_json(d.sampling);
  json exposures = json::array();  // a schedule the scene gave (the sensor's own is its keys)
  if (d.schedule_source != ScheduleSource::phases)
    for (const auto& e : d.exposures) {
      json entry = json::object();
      write_plain_exposure_keys(e, entry);
      exposures.push_back(entry);
    }
  json sequence = json::object();
  write_plain_sequence_keys(d.sequence, sequence);
  json parameters = json::object();
  for (const auto& [k, v] : d.parameters) parameters[k] = value_json(v);

  json out = {{"format", d.format},      {"sensor", sensor},
              {"sampling", sampling},    {"exposure", exposures},
              {"sequence", sequence},    {"camera", camera},
              {"light", lights},         {"object", objects},
              {"pipeline", pipeline},    {"default_pipeline", d.default_pipeline},
              {"parameters", parameters}};
  if (d.transient) {
    json transient = json::object();
    write_plain_transient_keys(*d.transient, transient);
    out["transient"] = transient;
  }
  return out;
}

namespace {

// A list of scalars, or of lists of scalars (a matrix's rows): written on one line.
bool is_flat(const json& j) {
  if (!j.is_array()) return !j.is_object();
  for (const json& e : j)
    if (e.is_object() ||
        (e.is_array() && std::any_of(e.begin(), e.end(), [](const json& x) { return x.is_structured(); })))
      return false;
  return true;
}

void append_text(const json& j, int indent, std::string& out) {
  const std::string inner(size_t(indent) + 2, ' ');
  auto close = [&](char bracket) {  // on a line of its own, at the opening line's indentation
    out += '\n';
    out.append(size_t(indent), ' ');
    out += bracket;
  };
  if (j.is_object() && !j.empty()) {
    out += "{";
    bool first = true;
    for (const auto& [key, value] : j.items()) {
      out += first ? "\n" : ",\n";
      first = false;
      out += inner;
      out += json(key).dump();
      out += ": ";
      append_text(value, indent + 2, out);
    }
    close('}');
  } else if (j.is_array() && !j.empty() && !is_flat(j)) {
    out += "[";
    for (size_t i = 0; i < j.size(); ++i) {
      out += i ? ",\n" : "\n";
      out += inner;
      append_text(j[i], indent + 2, out);
    }
    close(']');
  } else if (j.is_array()) {
    out += "[";
    for (size_t i = 0; i < j.size(); ++i) {
      if (i) out += ", ";
      append_text(j[i], indent, out);
    }
    out += "]";
  } else {
    out += j.dump();
  }
}

// A 4 x 4 matrix as a list of its rows.
json rows_of(const Eigen::Matrix4d& m) {
  json rows = json::array();
  for (int r = 0; r < 4; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
  return rows;
}

}  // namespace

json frame_meta(const SceneDesc& scene, int frame_index, uint64_t seed, const CameraPath& camera) {
  FrameTiming t = frame_timing(scene, frame_index, seed);
  json exposures = json::array();
  for (const auto& e : t.exposures) {
    json entry = {{"phase_offset_rad", e.phase_offset_rad},
                  {"start_time_s", e.start_time_s},
                  {"duration_s", e.duration_s},
                  {"modulation_frequency_hz", e.modulation_frequency_hz},
                  {"sample_times_s", e.sample_times_s}};
    if (camera) {
      entry["camera_to_world"] = rows_of(camera(e.middle_time_s()));
      if (e.sample_times_s.size() > 1) {
        json samples = json::array();
        for (double s : e.sample_times_s) samples.push_back(rows_of(camera(s)));
        entry["sample_camera_to_world"] = samples;
      }
    }
    exposures.push_back(entry);
  }
  json frame = {
      {"index", frame_index}, {"start_time_s", t.start_time_s}, {"gt_time_s", t.gt_time_s}, {"exposures", exposures}};
  if (camera) frame["camera_to_world"] = rows_of(camera(t.gt_time_s));
  return frame;
}

json make_meta(const SceneDesc& scene, const Intrinsics& k, const RunInfo& run, bool with_frames) {
  json frames = json::array();
  if (with_frames)
    for (int i = 0; i < scene.sequence.frames; ++i)
      frames.push_back(frame_meta(scene, i, run.seed, run.camera_to_world));
  json channels = json::object();
  auto describe = [&](const ChannelInfo& c) {
    const char* dtype = c.dtype == DType::f32 ? "float32" : c.dtype == DType::i32 ? "int32" : "uint8";
    const std::string unit = c.unit == "electrons" ? run.phase_unit : c.unit;
    const int components = c.components == 0 && scene.transient ? scene.transient->bins : c.components;
    channels[c.name] = {{"dtype", dtype}, {"components", components}, {"unit", unit}, {"meaning", c.meaning}};
  };
  for (const auto& name : run.channels) {
    if (auto info = describe_channel(name))
      describe(*info);
    else  // written by a stage of the scene's pipeline whose output tofsim does not know
      channels[name] = {{"meaning", "written by a [[pipeline]] stage of this scene (its type is in the npy header)"}};
  }
  json overrides = json::array();
  for (const Override& o : scene.overrides) overrides.push_back(o.remove ? "unset " + o.key : o.key + "=" + o.value);
  // What identifies the run beyond the resolved scene (run_identity.h).
  std::vector<std::string> channel_set = run.channels;  // their order changes no file
  std::sort(channel_set.begin(), channel_set.end());
  std::vector<std::string> format_set = run.formats;
  std::sort(format_set.begin(), format_set.end());
  format_set.erase(std::unique(format_set.begin(), format_set.end()), format_set.end());
  json identity = {{"output_version", kOutputVersion},
                   {"channels", channel_set},
                   {"formats", format_set},
                   {"overrides", overrides},
                   {"models", model_fingerprints(scene)},
                   {"files", file_fingerprints(run.input_files)}};
  // Options change the files' bytes, so they identify the run (a resume with others is refused).
  if (!run.format_options.empty()) identity["format_options"] = run.format_options;
  json meta = {{"tofsim_version", TOF_VERSION},
               {"width", k.width},
               {"height", k.height},
               {"fx", k.fx},
               {"fy", k.fy},
               {"cx", k.cx},
               {"cy", k.cy},
               {"distortion", k.distortion},
               {"modulation_frequency_hz", scene.sensor.modulation_frequency_hz},
               {"phases", scene.sensor.phases},
               {"seed", run.seed},
               {"phase_unit", run.phase_unit},
               {"formats", run.formats},
               {"channels", channels},
               {"run", identity},
               {"scene", scene_to_json(scene)}};
  if (scene.schedule_source != ScheduleSource::phases) {
    // What the schedule really is: its phase images, and its frequencies in order.
    meta["phases"] = scene.exposures.size();
    meta["modulation_frequency_hz"] = scene.exposures[0].modulation_frequency_hz;
    meta["modulation_frequencies_hz"] = scene.modulation_frequencies_hz();
    meta["unused_by_schedule"] = scene.unused_by_schedule;
  }
  if (!run.objects.empty()) {
    json objects = json::array();
    for (size_t i = 0; i < run.objects.size(); ++i) {
      json parts = json::array();
      for (const PartName& p : run.objects[i].parts)
        parts.push_back({{"id", p.id}, {"name", p.name}, {"material", p.material}});
      objects.push_back({{"id", i}, {"name", run.objects[i].name}, {"parts", parts}});
    }
    meta["objects"] = std::move(objects);
  }
  if (!run.stages.empty()) meta["stages"] = run.stages;
  if (run.pooled_frames > 0) meta["pooled_frames"] = run.pooled_frames;
  if (with_frames) meta["frames"] = std::move(frames);
  return meta;
}

std::string meta_text(const json& meta) {
  std::string out;
  append_text(meta, 0, out);
  return out + "\n";
}

void write_meta_file(const std::string& path, const nlohmann::json& meta_head, const SceneDesc& scene, uint64_t seed,
                     const CameraPath& camera) {
  // The frame list is spliced in where a marker stands, one entry at a time, with the
  // indentation meta_text gives an array element of a top-level key.
  const std::string marker = "@@tofsim frame list@@";  // no scene value is written in place of it
  json head = meta_head;
  head["frames"] = marker;
  const std::string text = meta_text(head);
  const std::string key = "\n  \"frames\": ";  // a top-level key: the only one indented by two
  const size_t found = text.find(key + "\"" + marker + "\"");
  if (found == std::string::npos) throw std::logic_error("meta.json: frame marker lost");
  const size_t at = found + key.size();

  AtomicFile file(path);
  std::FILE* out = std::fopen(file.temporary_path().c_str(), "wb");
  if (!out) throw RuntimeError(fmt::format("{}: cannot create: {}", path, std::strerror(errno)));
  std::string chunk = text.substr(0, at) + "[";
  const int frames = scene.sequence.frames;
  bool written = true;
  for (int i = 0; i < frames && written; ++i) {
    std::string entry = meta_text(frame_meta(scene, i, seed, camera));
    entry.pop_back();  // its newline
    chunk += i == 0 ? "\n    " : ",\n    ";
    for (char c : entry) {
      chunk += c;
      if (c == '\n') chunk += "    ";
    }
    if (chunk.size() > (1 << 20) || i + 1 == frames) {
      written = std::fwrite(chunk.data(), 1, chunk.size(), out) == chunk.size();
      chunk.clear();
    }
  }
  chunk += frames ? "\n  ]" : "]";
  chunk += text.substr(at + marker.size() + 2);
  written = written && std::fwrite(chunk.data(), 1, chunk.size(), out) == chunk.size();
  const int e = errno;
  if (std::fclose(out) != 0 || !written)
    throw RuntimeError(fmt::format("{}: cannot write: {}", path, std::strerror(written ? errno : e)));
  file.commit();
}

json read_meta_head(const std::string& path) {
  std::string text;
  try {
    text = read_file_bytes(path);  // a regular file, bounded
  } catch (const std::runtime_error& e) {
    throw RuntimeError(fmt::format("{}: cannot read: {}", path, e.what()));
  }
  if (const size_t depth = json_nesting_depth(text); depth > kJsonDepthLimit)
    throw RuntimeError(fmt::format("{}: not a readable meta.json: it nests {} levels deep", path, depth));
  try {
    // The frame list is skipped as it is parsed: identity checks need only the head.
    return json::parse(text, [](int depth, json::parse_event_t event, json& parsed) {
      return !(depth == 1 && event == json::parse_event_t::key && parsed == "frames");
    });
  } catch (const json::exception& e) {
    throw RuntimeError(fmt::format("{}: not a readable meta.json: {}", path, e.what()));
  }
}

}  // namespace tof
