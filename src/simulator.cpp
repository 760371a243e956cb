#include "tof/simulator.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <map>
#include <optional>
#include <set>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "tof/core/channel_id.h"
#include "tof/core/error.h"
#include "tof/core/random.h"
#include "tof/core/target_clones.h"
#include "tof/core/text.h"
#include "tof/render/renderer_registry.h"
#include "tof/render/ground_truth.h"
#include "tof/render/material.h"
#include "tof/render/indirect_filter.h"
#include "tof/core/channels.h"
#include "tof/sensor/pipeline.h"
#include "tof/scene/scene_keys.h"
#include "tof/scene/tracks.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

namespace tof {
namespace {

// The lens of the sensor; a distortion it cannot invert is reported at sensor.distortion.
Lens make_lens(const SceneDesc& desc, const Intrinsics& intrinsics) {
  try {
    return Lens(intrinsics, LensOptions{.depth_of_field = desc.sensor.depth_of_field,
                                        .aperture_diameter_m = desc.sensor.aperture_mm * 1e-3,
                                        .focus_distance_m = desc.sensor.focus_distance_m});
  } catch (const InputError& e) {
    if (!e.loc().empty()) throw;
    throw InputError(desc.loc("sensor.distortion"), e.message());
  }
}

// Exactly the same pose (rays from it are the same bits).
bool same_pose(const Pose& a, const Pose& b) {
  return a.position == b.position && a.orientation.coeffs() == b.orientation.coeffs();
}

}  // namespace

namespace {

// The names a scene gives that registries know (its renderer, its objects' materials), checked
// before anything is built or loaded: parsing the scene does not know the registries.
SceneDesc checked_against_registries(SceneDesc desc) {
  RendererRegistry::global().check(desc);
  check_object_materials(desc);
  return desc;
}

}  // namespace

Simulator::Simulator(SceneDesc desc, uint64_t seed)
    : seed_(seed),
      scene_(build_scene(checked_against_registries(std::move(desc)))),
      intrinsics_(Intrinsics::from_sensor(scene_.desc.sensor)),
      lens_(make_lens(scene_.desc, intrinsics_)),
      pattern_(SamplePattern::from_scene(scene_.desc.sampling, scene_.desc.sensor)),
      camera_track_(camera_track(scene_.desc.camera)),
      renderer_(RendererRegistry::global().create(scene_.desc.sampling.renderer, scene_)),
      pipeline_(std::make_unique<Pipeline>(scene_.desc, StageRegistry::global())) {
  for (const LightDesc& l : scene_.desc.lights) light_tracks_.push_back(light_track(l));
  // The gathering's samples are the ground truth's rays: one sample at the pixel centre
  // through the lens centre.
  const SamplePattern centre = SamplePattern::centre();
  centre_pattern_ = pattern_.count() == 1 && pattern_[0].du == centre[0].du && pattern_[0].dv == centre[0].dv &&
                    pattern_[0].lens == centre[0].lens;
  // A light a model file carries emits along its own frame's -z, which its pose turns.
  placed_lights_ = scene_.desc.lights;
  for (size_t i = 0; i < placed_lights_.size(); ++i)
    if (i < scene_.light_anchors.size() && scene_.light_anchors[i] && placed_lights_[i].direction)
      placed_lights_[i].direction = Vec3d{0, 0, -1};
  pooled_passes_ = pooled_passes();
}

Simulator::~Simulator() = default;

FrameTiming Simulator::timing(int frame_index) const { return frame_timing(scene_.desc, frame_index, seed_); }

Frame Simulator::render(int frame_index, const std::function<bool()>& cancelled) const {
  if (pooled_passes_ > 0) {
    // A still sequence: this frame's exact light, and the sampled light of the whole sequence.
    Frame frame = gather_pass(frame_index, 0, cancelled, 0, true);
    const Frame& pooled = pooled_sampled_light(cancelled);
    for (const auto& [name, channel] : pooled.channels) frame.channels[name] = channel;
    run_pixel_stages(frame, cancelled, pooled_passes_);
    return frame;
  }
  Frame frame = gather_taps(frame_index, 0, cancelled);
  if (!pipeline_->empty()) run_pixel_stages(frame, cancelled);
  return frame;
}

const Frame& Simulator::pooled_sampled_light(const std::function<bool()>& cancelled) const {
  std::lock_guard lock(pooled_mutex_);
  if (pooled_) return *pooled_;
  // Isolated: while this thread waits for the passes' tasks it runs none of another caller's,
  // which might wait for this lock.
  Frame sum;
  tbb::this_task_arena::isolate([&] {
    for (int g = 0; g < pooled_passes_; ++g) {
      Frame pass = gather_pass(g, 0, cancelled, indirect_samples_used(desc().sampling), false);
      for (auto& [name, channel] : pass.channels) {
        if (name.rfind("sampled_", 0) != 0) continue;
        if (g == 0) {
          sum.channels[name] = std::move(channel);
          continue;
        }
        float* into = sum.channels.at(name).data<float>();
        const float* add = channel.data<float>();
        for (size_t i = 0, n = channel.element_count(); i < n; ++i) into[i] += add[i];
      }
    }
  });
  const float mean = 1.0f / float(pooled_passes_);
  for (auto& [name, channel] : sum.channels) {
    float* v = channel.data<float>();
    for (size_t i = 0, n = channel.element_count(); i < n; ++i) v[i] *= mean;
  }
  pooled_ = std::make_unique<Frame>(std::move(sum));
  return *pooled_;
}

int Simulator::pooled_passes() const {
  const SamplingDesc& sampling = desc().sampling;
  const int paths = indirect_samples_used(sampling);
  if (!sampling.pool_still_paths || sampling.bounces < 1 || !pipeline_->keeps_sampled_light_apart() ||
      frame_count() < 2 || paths >= kPooledPathsLimit)
    return 0;
  // Nothing moves over the whole sequence, and every frame's exposures are frame 0's (the same
  // light at the same times within the frame): then every frame sees the same light paths.
  const FrameTiming first = timing(0);
  if (!static_over_frame(first)) return 0;
  const int passes = std::min(frame_count(), std::max(1, kPooledPathsLimit / paths));
  for (int f = 1; f < frame_count(); ++f) {
    const FrameTiming t = timing(f);
    if (t.exposures.size() != first.exposures.size() || !static_over_frame(t)) return 0;
    for (size_t i = 0; i < t.exposures.size(); ++i) {
      const Exposure &a = t.exposures[i], &b = first.exposures[i];
      if (a.modulation_frequency_hz != b.modulation_frequency_hz || a.phase_offset_rad != b.phase_offset_rad ||
          a.duration_s != b.duration_s || a.sample_times_s.size() != b.sample_times_s.size())
        return 0;
    }
    if (!same_view(t.exposures[0].sample_times_s[0], first.exposures[0].sample_times_s[0])) return 0;
  }
  return passes;
}

double Simulator::flow_time_s(int frame_index) const {
  if (frame_index + 1 < frame_count()) return timing(frame_index + 1).gt_time_s;
  return timing(frame_index).gt_time_s + 1.0 / desc().sensor.frame_rate_hz;
}

void Simulator::add_flow(Frame& frame, FlowChannels channels) const {
  const FrameTiming t = timing(frame.index);
  tof::add_flow(*renderer_, view_at(t.gt_time_s), view_at(flow_time_s(frame.index)), frame, channels);
}

Frame Simulator::gather_taps(int frame_index, int path_pass, const std::function<bool()>& cancelled) const {
  return gather_pass(frame_index, path_pass, cancelled, indirect_samples_used(scene_.desc.sampling), true);
}

Frame Simulator::gather_pass(int frame_index, int path_pass, const std::function<bool()>& cancelled,
                             int indirect_samples, bool with_truth) const {
  auto check = [&] {
    if (cancelled && cancelled()) throw Cancelled();
  };
  if (frame_index < 0 || frame_index >= frame_count())
    throw InputError(fmt::format("frame {} is outside the sequence (0 .. {})", frame_index, frame_count() - 1));
  const FrameTiming t = timing(frame_index);
  const bool still = static_over_frame(t);
  // A still frame whose samples are the pixel-centre rays at the ground truth's pose takes the
  // ground truth from its own gathering instead of tracing the same rays again.
  const bool truth_from_samples = still && !pipeline_->empty() && centre_pattern_ &&
                                  same_pose(camera_pose(t.gt_time_s), camera_pose(t.exposures[0].sample_times_s[0]));
  Frame frame;
  std::optional<GroundTruthImage> truth;
  if (with_truth && truth_from_samples)
    truth.emplace(frame, lens_, camera_pose(t.gt_time_s));
  else if (with_truth)
    frame = render_ground_truth(*renderer_, view_at(t.gt_time_s));
  frame.index = frame_index;
  if (pipeline_->empty()) return frame;

  const StageContext context = stage_context(t, 0);
  // The sample stages add straight into the frame's (zeroed) tap channels.
  TapSums taps;
  const size_t pixels = size_t(intrinsics_.width) * intrinsics_.height;
  for (size_t i = 0; i < t.exposures.size(); ++i) {
    taps.a.emplace_back(frame.add(channel::tap_a, i, intrinsics_.width, intrinsics_.height), pixels);
    taps.b.emplace_back(frame.add(channel::tap_b, i, intrinsics_.width, intrinsics_.height), pixels);
  }
  const bool transient = t.exposures.size() > 0 && scene_.desc.transient && pipeline_->has("transient");
  if (transient) {
    const int bins = scene_.desc.transient->bins;
    taps.transient = {frame.add(channel::transient, intrinsics_.width, intrinsics_.height, bins),
                      pixels * size_t(bins)};
  }
  // The sampled paths' light apart from the exact light, for the stage that reads it.
  if (scene_.desc.sampling.bounces >= 1 && pipeline_->keeps_sampled_light_apart()) {
    for (size_t i = 0; i < t.exposures.size(); ++i) {
      taps.sampled_a.emplace_back(frame.add(channel::sampled_tap_a, i, intrinsics_.width, intrinsics_.height), pixels);
      taps.sampled_b.emplace_back(frame.add(channel::sampled_tap_b, i, intrinsics_.width, intrinsics_.height), pixels);
    }
    if (transient) {
      const int bins = scene_.desc.transient->bins;
      taps.sampled_transient = {frame.add(channel::sampled_transient, intrinsics_.width, intrinsics_.height, bins),
                                pixels * size_t(bins)};
    }
  }
  tbb::enumerable_thread_specific<SampleValues> scratch;
  const uint64_t paths = path_key(frame_index, path_pass);
  if (still) {
    // Every exposure would trace the same rays (and, by the common random numbers, the same
    // light paths): trace each temporal sample once and run every exposure's sample stages on
    // it. A pixel's taps get the same terms in the same order, so the bytes are those of
    // tracing each exposure at its own times.
    const std::vector<double>& times = t.exposures[0].sample_times_s;
    const float time_weight = 1.0f / float(times.size());
    for (size_t j = 0; j < times.size(); ++j) {
      check();
      View view = view_at(times[j]);
      view.indirect_samples = indirect_samples;
      view.fields = sample_fields();
      if (truth && j == 0) view.fields.add(GroundTruthImage::fields());
      view.path_key = paths;
      view.temporal_index = int(j);
      gather_image(*renderer_, view, [&](const Tile&, const SampleBuffer& samples) {
        if (truth && j == 0) truth->fill(samples);
        SampleValues& values = scratch.local();
        for (size_t i = 0; i < t.exposures.size(); ++i)
          for (const auto& stage : pipeline_->sample_stages())
            stage->run(context, int(i), samples, values, taps, time_weight);
      });
    }
  } else {
    for (size_t i = 0; i < t.exposures.size(); ++i) {
      const float time_weight = 1.0f / float(t.exposures[i].sample_times_s.size());
      check();
      gather_exposure(
          t, int(i),
          [&](const Tile&, const SampleBuffer& samples, int) {
            SampleValues& values = scratch.local();
            for (const auto& stage : pipeline_->sample_stages())
              stage->run(context, int(i), samples, values, taps, time_weight);
          },
          sample_fields(), path_pass, indirect_samples);
    }
  }
  return frame;
}

StageContext Simulator::stage_context(const FrameTiming& timing, int sampled_paths) const {
  return {.lights = &scene_.desc.lights,
          .transient = scene_.desc.transient ? &*scene_.desc.transient : nullptr,
          .timing = &timing,
          .lens = &lens_,
          .seed = seed_,
          .width = intrinsics_.width,
          .height = intrinsics_.height,
          .tap_chain = &pipeline_->tap_chain(),
          .sampled_paths = sampled_paths};
}

namespace {

// Whether any of x[0 .. n) is a NaN or an infinity (all exponent bits set), as a loop without
// branches that the compiler vectorises: the check runs over every float channel of every frame.
TOF_TARGET_CLONES bool any_non_finite(const float* __restrict x, size_t n) {
  uint32_t found = 0;
  for (size_t i = 0; i < n; ++i) {
    const uint32_t bits = __builtin_bit_cast(uint32_t, x[i]);
    found |= uint32_t((bits & 0x7f800000u) == 0x7f800000u);
  }
  return found != 0;
}

// The last check before anything is written: a pixel whose measured values (any float channel
// but the ground truth) are not finite is no measurement, whatever made them so (extreme keys,
// a plugin's arithmetic). It is marked not valid, said once per process.
void mark_non_finite_not_valid(Frame& frame) {
  auto v = frame.channels.find(channel::valid.name);
  if (v == frame.channels.end() || v->second.dtype != DType::u8) return;
  uint8_t* valid = v->second.data<uint8_t>();
  const size_t pixels = size_t(v->second.width) * size_t(v->second.height);
  std::atomic<size_t> marked{0};
  std::string first;
  for (const auto& [name, c] : frame.channels) {
    if (c.dtype != DType::f32 || name.rfind("gt_", 0) == 0 || size_t(c.width) * size_t(c.height) != pixels) continue;
    const float* x = c.data<float>();
    const size_t per_pixel = size_t(c.components);
    // Blocks of rows in parallel; only a block with a value that is not finite is walked pixel by pixel.
    constexpr size_t kBlock = 4096;
    const size_t marked_before = marked;
    tbb::parallel_for(tbb::blocked_range<size_t>(0, pixels, kBlock), [&](const tbb::blocked_range<size_t>& r) {
      if (!any_non_finite(x + r.begin() * per_pixel, (r.end() - r.begin()) * per_pixel)) return;
      size_t here = 0;
      for (size_t p = r.begin(); p < r.end(); ++p)
        for (size_t k = 0; k < per_pixel; ++k)
          if (!std::isfinite(x[p * per_pixel + k])) {
            here += valid[p] ? 1 : 0;
            valid[p] = 0;
            break;
          }
      marked += here;
    });
    if (marked > marked_before && first.empty()) first = name;
  }
  static std::atomic<bool> said{false};
  if (marked && !said.exchange(true))
    spdlog::warn("frame {}: {} pixel(s) with values that are not finite (first in '{}') marked not valid (said once)",
                 frame.index, marked.load(), first);
}

}  // namespace

void Simulator::run_pixel_stages(Frame& frame, const std::function<bool()>& cancelled, int path_passes) const {
  if (cancelled && cancelled()) throw Cancelled();
  const FrameTiming t = timing(frame.index);
  const bool sampled = frame.has(channel::sampled_tap_a.name(0));
  const StageContext context =
      stage_context(t, sampled ? indirect_samples_used(desc().sampling) * std::max(1, path_passes) : 0);
  tof::run_pixel_stages(pipeline_->pixel_stages(), context, frame);
  mark_non_finite_not_valid(frame);
}

std::vector<std::string> Simulator::input_files() const {
  std::set<std::string> files;
  std::set<const Model*> seen;
  for (const SceneObject& o : scene_.objects)
    if (o.model && seen.insert(o.model.get()).second)
      files.insert(o.model->dependencies.begin(), o.model->dependencies.end());
  for (const LightDesc& l : desc().lights)
    if (!l.profile_file.empty()) {
      const std::filesystem::path p(l.profile_file);
      files.insert((p.is_absolute() ? p : std::filesystem::path(desc().directory) / p).lexically_normal().string());
    }
  files.insert(pipeline_->input_files().begin(), pipeline_->input_files().end());
  return {files.begin(), files.end()};
}

std::vector<ObjectName> Simulator::object_names() const {
  std::vector<ObjectName> out;
  for (size_t i = 0; i < scene_.objects.size(); ++i) {
    const SceneObject& o = scene_.objects[i];
    ObjectName named{o.name, {}};
    if (!o.model) {  // a built-in shape: part 0, its reflection model
      named.parts.push_back({0, o.name, i < desc().objects.size() ? desc().objects[i].material : ""});
      out.push_back(std::move(named));
      continue;
    }
    // Each part id the meshes hold, with the material of its first triangle.
    std::map<uint32_t, std::string> material_of;
    auto collect = [&](const Mesh& mesh) {
      for (size_t t = 0; t < mesh.triangles.size(); ++t) {
        const uint32_t part = mesh.triangle_part.empty() ? 0 : mesh.triangle_part[t];
        if (material_of.count(part)) continue;
        const uint32_t m = t < mesh.triangle_material.size() ? mesh.triangle_material[t] : 0;
        material_of[part] = m < mesh.materials.size() ? mesh.materials[m].name : "";
      }
    };
    collect(o.model->static_mesh);
    for (const Mesh& part : o.model->parts) collect(part);
    for (const auto& [part, material] : material_of) {
      const std::string& file_name = part < o.model->part_names.size() ? o.model->part_names[part] : "";
      named.parts.push_back({int(part), file_name.empty() ? fmt::format("part {}", part) : file_name, material});
    }
    out.push_back(std::move(named));
  }
  return out;
}

std::vector<std::string> Simulator::select_channels(const std::vector<std::string>& names) const {
  if (names.empty()) return default_channels();
  std::vector<std::string> known;
  for (const auto& c : channel_table()) known.push_back(c.name);
  for (int i = 0; i < phase_images(); ++i) known.push_back(phase_channel(i).name);
  const std::vector<std::string> available = available_channels();
  for (const auto& c : available)
    if (std::find(known.begin(), known.end(), c) == known.end()) known.push_back(c);
  std::vector<std::string> out;
  for (const auto& name : names) {
    if (std::find(known.begin(), known.end(), name) == known.end())
      throw InputError(fmt::format("unknown channel '{}'{}", name, did_you_mean(name, known)));
    if (std::find(available.begin(), available.end(), name) == available.end())
      throw InputError(
          fmt::format("no stage of this scene's pipeline writes '{}'; available: {}", name, fmt::join(available, ",")));
    if (std::find(out.begin(), out.end(), name) == out.end()) out.push_back(name);
  }
  return out;
}

const Renderer& Simulator::renderer() const { return *renderer_; }

SampleFields Simulator::sample_fields() const { return pipeline_->sample_fields(); }

ExportContext Simulator::export_context(std::string root, std::vector<std::string> channels) const {
  ExportContext context{std::move(root), std::move(channels), available_channels(), &lens_,
                        unambiguous_range_m(desc())};
  context.camera_of = [this](int frame_index) {
    const FrameTiming t = timing(frame_index);
    return FrameCamera{t.start_time_s, t.gt_time_s, camera_to_world(t.gt_time_s)};
  };
  context.camera_to_world = [this](double time_s) { return camera_to_world(time_s); };
  context.phase_unit = phase_unit();
  context.frame_rate_hz = desc().sensor.frame_rate_hz;
  return context;
}

std::string Simulator::phase_unit() const { return pipeline_->tap_chain().digitised ? "DN" : "electrons"; }

int Simulator::phase_images() const { return scene_.desc.phase_images(); }

std::vector<std::string> Simulator::available_channels() const {
  std::vector<std::string> out = ground_truth_channels();
  out.insert(out.end(), flow_channels().begin(), flow_channels().end());
  auto add = [&](const std::string& c) {
    if (std::find(out.begin(), out.end(), c) == out.end()) out.push_back(c);
  };
  for (const auto& w : pipeline_->written_channels()) {
    if (!is_indexed_pattern(w))
      add(w);
    else
      for (int i = 0; i < phase_images(); ++i) add(indexed_name(w, size_t(i)));
  }
  return out;
}

std::vector<std::string> Simulator::default_channels() const {
  const std::vector<std::string> available = available_channels();
  const std::vector<std::string> standard = contract_channels(phase_images());
  std::vector<std::string> out;
  for (const auto& c : standard)
    if (std::find(available.begin(), available.end(), c) != available.end()) out.push_back(c);
  // A scene that asks for a transient gets it written.
  if (std::find(available.begin(), available.end(), channel::transient.name) != available.end())
    out.push_back(channel::transient.name);
  // So do the channels its stages add (an expression's output, a plugin's), but not the
  // intermediates every pipeline has (taps, the saturation mask) or part_id, which is asked for.
  for (const auto& c : available) {
    const bool intermediate = channel::tap_a.names(c) || channel::tap_b.names(c) || channel::sampled_tap_a.names(c) ||
                              channel::sampled_tap_b.names(c) || c == channel::sampled_transient.name ||
                              c == channel::saturated.name || c == channel::distance_sigma.name ||
                              c == channel::part_id.name || c == channel::transient.name ||
                              std::find(flow_channels().begin(), flow_channels().end(), c) != flow_channels().end();
    if (!intermediate && std::find(standard.begin(), standard.end(), c) == standard.end()) out.push_back(c);
  }
  return out;
}

void Simulator::gather_exposure(const FrameTiming& timing, int exposure,
                                const std::function<void(const Tile&, const SampleBuffer&, int)>& consume,
                                SampleFields fields, int path_pass, int indirect_samples) const {
  const Exposure& e = timing.exposures.at(size_t(exposure));
  for (size_t j = 0; j < e.sample_times_s.size(); ++j) {
    View view = view_at(e.sample_times_s[j]);
    if (indirect_samples >= 0) view.indirect_samples = indirect_samples;
    view.fields = fields;
    // The frame's exposures share their light paths (common random numbers): what differs
    // between them is then the sensor's doing, not the path sampling's.
    view.path_key = path_key(timing.index, path_pass);
    view.temporal_index = int(j);
    gather_image(*renderer_, view, [&](const Tile& tile, const SampleBuffer& b) { consume(tile, b, int(j)); });
  }
}

Eigen::Matrix4d Simulator::camera_to_world(double time_s) const { return opencv_camera_to_world(camera_pose(time_s)); }

Pose Simulator::camera_pose(double time_s) const {
  return scene_.camera_anchor ? scene_.pose_of(*scene_.camera_anchor, time_s) : camera_track_.at(time_s);
}

std::vector<LightPlacement> Simulator::lights_at(double time_s) const {
  std::vector<Pose> poses;
  for (size_t i = 0; i < light_tracks_.size(); ++i) {
    const bool carried = i < scene_.light_anchors.size() && scene_.light_anchors[i];
    poses.push_back(carried ? scene_.pose_of(*scene_.light_anchors[i], time_s)
                            : Pose{light_tracks_[i].at(time_s).position});
  }
  return place_lights(placed_lights_, poses, camera_pose(time_s));
}

uint64_t Simulator::path_key(int frame_index, int path_pass) const {
  const uint64_t stream = uint64_t(RandomStream::light_paths);
  return path_pass == 0 ? random_bits(seed_, stream, uint64_t(frame_index))
                        : random_bits(seed_, stream, uint64_t(frame_index), uint64_t(path_pass));
}

bool Simulator::static_over_frame(const FrameTiming& timing) const {
  // The same pose for every time: a scene in which nothing moves, and equal camera and light
  // poses (asked of the tracks, without posing anything).
  if (trace_each_exposure_ || timing.exposures.empty() || !renderer_->static_scene()) return false;
  const std::vector<double>& first = timing.exposures[0].sample_times_s;
  for (const Exposure& e : timing.exposures) {
    if (e.sample_times_s.size() != first.size()) return false;
    for (size_t j = 0; j < e.sample_times_s.size(); ++j)
      if (!same_view(e.sample_times_s[j], first[0])) return false;
  }
  return true;
}

bool Simulator::same_view(double time_s, double other_time_s) const {
  if (!same_pose(camera_pose(time_s), camera_pose(other_time_s))) return false;
  const std::vector<LightPlacement> l = lights_at(time_s), other = lights_at(other_time_s);
  for (size_t i = 0; i < l.size(); ++i)
    if (l[i].position_world != other[i].position_world || l[i].axis_world != other[i].axis_world) return false;
  return true;
}

View Simulator::view_at(double time_s) const {
  View view;
  view.lens = &lens_;
  view.pattern = &pattern_;
  view.scene = renderer_->pose(time_s);
  view.camera_to_world = camera_pose(time_s);
  view.lights = lights_at(time_s);
  view.shadows = scene_.desc.sampling.shadows;
  view.bounces = scene_.desc.sampling.bounces;
  view.indirect_samples = indirect_samples_used(scene_.desc.sampling);
  return view;
}

}  // namespace tof
