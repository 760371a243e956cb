#include "tof/io/meta.h"

#include "tof/io/channels.h"
#include "tof/render/schedule.h"

namespace tof {
namespace {

using nlohmann::json;

json axis_angle(const AxisAngle& a) { return {{"axis", a.axis}, {"angle_deg", a.angle_deg}}; }

const char* interpolation_name(Interpolation i) { return i == Interpolation::linear ? "linear" : "catmull-rom"; }
const char* rotation_name(RotationInterpolation r) { return r == RotationInterpolation::slerp ? "slerp" : "squad"; }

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

json scene_to_json(const SceneDesc& d) {
  const SensorDesc& s = d.sensor;
  json sensor = {
      {"resolution", {s.width, s.height}},
      {"distortion", s.distortion},
      {"modulation_frequency_hz", s.modulation_frequency_hz},
      {"phases", s.phases},
      {"frame_rate_hz", s.frame_rate_hz},
      {"exposure_time_s", s.exposure_time_s},
      {"readout_time_s", s.readout_time_s},
      {"correlation", s.correlation},
      {"noise", s.noise},
      {"pixel_pitch_um", s.pixel_pitch_um},
      {"fill_factor", s.fill_factor},
      {"quantum_efficiency", s.quantum_efficiency},
      {"wavelength_nm", s.wavelength_nm},
      {"demodulation_contrast", s.demodulation_contrast},
      {"full_well_e", s.full_well_e},
      {"read_noise_e", s.read_noise_e},
      {"aperture_mm", s.aperture_mm},
      {"focal_length_mm", s.focal_length_mm},
      {"depth_of_field", s.depth_of_field},
      {"focus_distance_m", s.focus_distance_m},
      {"ambient_w_m2", s.ambient_w_m2},
  };
  if (s.fx) {
    sensor["fx"] = *s.fx;
    sensor["fy"] = *s.fy;
  } else {
    sensor["fov_deg"] = s.fov_deg;
  }
  if (s.cx) sensor["cx"] = *s.cx;
  if (s.cy) sensor["cy"] = *s.cy;

  json camera = {{"position", d.camera.position},
                 {"up", d.camera.up},
                 {"interpolation", interpolation_name(d.camera.interpolation)},
                 {"rotation_interpolation", rotation_name(d.camera.rotation_interpolation)},
                 {"loop", d.camera.loop},
                 {"keys", keys_json(d.camera.keys)}};
  if (d.camera.orientation) camera["orientation"] = axis_angle(*d.camera.orientation);
  else camera["look_at"] = d.camera.look_at;

  json lights = json::array();
  for (const auto& l : d.lights) {
    json keys = json::array();
    for (const auto& k : l.keys) keys.push_back({{"time_s", k.time_s}, {"offset", k.position.value_or(l.offset)}});
    json j = {{"offset", l.offset}, {"power_w", l.power_w}, {"interpolation", interpolation_name(l.interpolation)},
              {"loop", l.loop}, {"keys", keys}};
    if (l.cone_deg) j["cone_deg"] = *l.cone_deg;
    lights.push_back(j);
  }
  json objects = json::array();
  for (const auto& o : d.objects) {
    json j = {{"name", o.name},
              {"position", o.position},
              {"orientation", axis_angle(o.orientation)},
              {"scale", o.scale},
              {"interpolation", interpolation_name(o.interpolation)},
              {"rotation_interpolation", rotation_name(o.rotation_interpolation)},
              {"loop", o.loop},
              {"keys", keys_json(o.keys)}};
    switch (o.shape) {
      case BuiltinShape::plane: j["shape"] = "plane"; j["size"] = {o.size[0], o.size[1]}; break;
      case BuiltinShape::box: j["shape"] = "box"; j["size"] = o.size; break;
      case BuiltinShape::sphere: j["shape"] = "sphere"; j["radius"] = o.radius; break;
      case BuiltinShape::none: j["file"] = o.file; break;
    }
    if (o.nir_reflectivity) j["nir_reflectivity"] = *o.nir_reflectivity;
    objects.push_back(j);
  }
  json pipeline = json::array();
  for (const auto& st : d.pipeline) {
    json j = {{"stage", st.stage}};
    for (const auto& [k, v] : st.values) j[k] = value_json(v);
    pipeline.push_back(j);
  }
  const char* weights = d.sampling.weights == SampleWeights::box        ? "box"
                        : d.sampling.weights == SampleWeights::gaussian ? "gaussian"
                                                                        : "matrix";
  json sampling = {{"spatial", d.sampling.spatial}, {"temporal", d.sampling.temporal}, {"lens", d.sampling.lens},
                   {"weights", weights},         {"gaussian_sigma_px", d.sampling.gaussian_sigma_px},
                   {"shadows", d.sampling.shadows}, {"jitter", d.sampling.jitter}};
  if (!d.sampling.weight_matrix.empty()) sampling["weight_matrix"] = d.sampling.weight_matrix;
  json exposures = json::array();
  for (const auto& e : d.exposures)
    exposures.push_back({{"modulation_frequency_hz", e.modulation_frequency_hz},
                         {"phase_offset_deg", e.phase_offset_deg},
                         {"start_s", e.start_s},
                         {"duration_s", e.duration_s}});
  json parameters = json::object();
  for (const auto& [k, v] : d.parameters) parameters[k] = value_json(v);

  return {{"format", d.format},
          {"sensor", sensor},
          {"sampling", sampling},
          {"exposure", exposures},
          {"sequence", {{"frames", d.sequence.frames}, {"start_time_s", d.sequence.start_time_s}}},
          {"camera", camera},
          {"light", lights},
          {"object", objects},
          {"pipeline", pipeline},
          {"parameters", parameters}};
}

json make_meta(const SceneDesc& scene, const Intrinsics& k, const RunInfo& run) {
  json frames = json::array();
  for (int i = 0; i < scene.sequence.frames; ++i) {
    FrameTiming t = frame_timing(scene, i, run.seed);
    json exposures = json::array();
    for (const auto& e : t.exposures)
      exposures.push_back({{"phase_offset_rad", e.phase_offset_rad},
                           {"start_time_s", e.start_time_s},
                           {"duration_s", e.duration_s},
                           {"modulation_frequency_hz", e.modulation_frequency_hz},
                           {"sample_times_s", e.sample_times_s}});
    frames.push_back({{"index", i}, {"start_time_s", t.start_time_s}, {"gt_time_s", t.gt_time_s}, {"exposures", exposures}});
  }
  json channels = json::object();
  auto describe = [&](const ChannelInfo& c) {
    const char* dtype = c.dtype == DType::f32 ? "float32" : c.dtype == DType::i32 ? "int32" : "uint8";
    const std::string unit = c.unit == "electrons" ? run.phase_unit : c.unit;
    channels[c.name] = {{"dtype", dtype}, {"components", c.components}, {"unit", unit}, {"meaning", c.meaning}};
  };
  for (const auto& name : run.channels) {
    if (auto info = describe_channel(name)) describe(*info);
    else  // written by a stage of the scene's pipeline whose output tofsim does not know
      channels[name] = {{"meaning", "written by a [[pipeline]] stage of this scene (its type is in the npy header)"}};
  }
  return {{"tofsim_version", TOF_VERSION},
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
          {"frames", frames},
          {"scene", scene_to_json(scene)}};
}

}  // namespace tof
