#pragma once
// Ties the pieces together: scene file -> loaded scene -> committed renderer -> frames.
// Any frame can be rendered on its own (random access), from any thread.
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "tof/core/frame.h"
#include "tof/io/format.h"
#include "tof/io/meta.h"
#include "tof/render/camera.h"
#include "tof/render/lens.h"
#include "tof/render/pixel_samples.h"
#include "tof/render/renderer.h"
#include "tof/render/scene_flow.h"
#include "tof/sensor/schedule.h"
#include "tof/import/scene.h"

namespace tof {

class Pipeline;
struct StageContext;

class Simulator {
 public:
  // Loads every model and builds the acceleration structures. Throws InputError.
  explicit Simulator(SceneDesc desc, uint64_t seed = 0);
  ~Simulator();

  int frame_count() const { return scene_.desc.sequence.frames; }
  const Scene& scene() const { return scene_; }
  const SceneDesc& desc() const { return scene_.desc; }
  const Intrinsics& intrinsics() const { return intrinsics_; }
  const Lens& lens() const { return lens_; }
  const SamplePattern& pattern() const { return pattern_; }
  const Renderer& renderer() const;
  // The view of the scene at a time: camera pose, lens, samples, illuminators.
  View view_at(double time_s) const;
  FrameTiming timing(int frame_index) const;

  // Ground truth, then the Sensor Simulation Unit: every exposure's temporal samples gathered
  // at their own times through the sample stages into taps, then the pixel stages.
  // `cancelled`, when given, is asked before each exposure and the pixel stages; once it says
  // true the render throws Cancelled.
  Frame render(int frame_index, const std::function<bool()>& cancelled = {}) const;
  // Adds the optical and scene flow ground truth (flow, scene_flow; docs/output.md) to a frame
  // render() made: its pixel-centre hits at gt_time_s carried to the next frame's gt_time_s
  // (the last frame: gt_time_s + 1 / frame_rate_hz). Not computed by render() itself, so that
  // a run that writes neither channel traces no more rays.
  void add_flow(Frame& frame, FlowChannels channels = {true, true}) const;
  // The time flow carries frame `frame_index` to.
  double flow_time_s(int frame_index) const;
  // render() in two halves. gather_taps: the ground truth and the sample stages' results (the
  // tap sums tap_a_<i>, tap_b_<i> and the transient), before any pixel stage; `path_pass` > 0
  // traces another, independent set of light paths of the frame (pass 0 is render()'s), so
  // that averaging the taps of passes refines a multipath frame progressively.
  // run_pixel_stages: the rest of render() on such a frame.
  // With the indirect filter in the pipeline the frame holds the sampled paths' light apart
  // (sampled_tap_*), and run_pixel_stages adds it to the taps; `path_passes` says how many
  // passes' light the frame's sampled channels average (their mean), so that the filter
  // narrows with their paths. (render() of a still sequence pools the sampled light of the
  // sequence's frames; gather_taps gives one frame's.)
  Frame gather_taps(int frame_index, int path_pass = 0, const std::function<bool()>& cancelled = {}) const;
  void run_pixel_stages(Frame& frame, const std::function<bool()>& cancelled = {}, int path_passes = 1) const;
  // The frames whose light paths render() pools into every frame's sampled light: 0 unless the
  // sequence is still (nothing moves over any frame and between frames, every frame's exposures
  // alike), the indirect filter is in the pipeline and sampling.pool_still_paths holds; then
  // min(frames, kPooledPathsLimit / paths per sample).
  int pooled_frames() const { return pooled_passes_; }
  static constexpr int kPooledPathsLimit = 1024;

  // Gathers every temporal sample of exposure `exposure` of a frame: the scene is posed at
  // each sample's own time. `consume` gets the tile, its samples (with `fields` filled) and
  // the temporal sample index.
  void gather_exposure(const FrameTiming& timing, int exposure,
                       const std::function<void(const Tile&, const SampleBuffer&, int)>& consume,
                       SampleFields fields = SampleFields::all(), int path_pass = 0, int indirect_samples = -1) const;
  uint64_t seed() const { return seed_; }
  const Pipeline& pipeline() const { return *pipeline_; }
  // The camera's pose (rig frame to world) at a time.
  Pose camera_pose(double time_s) const;
  // The same pose as a 4 x 4 matrix from the OpenCV camera frame (x right, y down, z forward)
  // to world coordinates: what meta.json, the EXR headers and Python give.
  Eigen::Matrix4d camera_to_world(double time_s) const;
  // The illuminators' placements at a time (cheap: nothing is posed for tracing).
  std::vector<LightPlacement> lights_at(double time_s) const;
  // What the output formats need to write `channels` of this simulator's frames under `root`.
  ExportContext export_context(std::string root, std::vector<std::string> channels) const;
  // The per-sample values render() gathers: those the pipeline's sample stages read.
  SampleFields sample_fields() const;

  // A debug and benchmark switch: trace every exposure at its own times and the ground truth
  // apart even where nothing moves over a frame (the same bytes, more traces).
  void set_trace_each_exposure(bool on) { trace_each_exposure_ = on; }

  // Every file the run reads besides the scene and its objects' model files: what the models'
  // loaders read (.mtl, buffers, textures, Inlines), light profiles, the stages' files, plugins
  // and Python modules; sorted, each once. The run's identity hashes them.
  std::vector<std::string> input_files() const;
  // What object_id and part_id name: each object with the parts its meshes hold (meta.json).
  std::vector<ObjectName> object_names() const;

  // "DN" when the pipeline digitises (an adc stage), else "electrons".
  std::string phase_unit() const;
  // Phase images per frame: the explicit schedule's (SceneDesc::exposures).
  int phase_images() const;
  // Every channel a rendered frame holds: the ground truth and what the pipeline writes.
  std::vector<std::string> available_channels() const;
  // The standard channels (docs/output.md) among them: what is written by default.
  std::vector<std::string> default_channels() const;
  // `names` checked (unknown names with a did-you-mean; names no stage writes) and without
  // repeats; the default channels when empty. Throws InputError.
  std::vector<std::string> select_channels(const std::vector<std::string>& names) const;

 private:
  // gather_taps with `indirect_samples` paths per camera sample (the scene's, or 0 for the
  // light that comes without sampled paths); without `with_truth` the frame holds no ground
  // truth (the taps, the transient and the sampled light only).
  Frame gather_pass(int frame_index, int path_pass, const std::function<bool()>& cancelled, int indirect_samples,
                    bool with_truth) const;
  // The key of a frame's light paths, shared by its exposures.
  uint64_t path_key(int frame_index, int path_pass = 0) const;
  // What the stages see of a frame with this timing (valid while `timing` lives).
  StageContext stage_context(const FrameTiming& timing, int sampled_paths) const;
  // The mean sampled light (sampled_tap_*, sampled_transient) of the first pooled_frames()
  // frames' paths, computed once, by the first render() that asks.
  const Frame& pooled_sampled_light(const std::function<bool()>& cancelled) const;
  int pooled_passes() const;  // what pooled_frames() says, worked out once
  // Whether nothing (objects, camera, lights) moves over the frame's acquisition, so that
  // every exposure's temporal samples see the same rays.
  bool static_over_frame(const FrameTiming& timing) const;
  // Whether the camera and the lights are where they are at `other_time_s` (the same bits).
  bool same_view(double time_s, double other_time_s) const;

  uint64_t seed_;
  Scene scene_;
  Intrinsics intrinsics_;
  Lens lens_;
  SamplePattern pattern_;
  PoseTrack camera_track_;
  std::vector<PoseTrack> light_tracks_;
  bool centre_pattern_ = false;  // the pattern is the ground truth's ray alone
  bool trace_each_exposure_ = false;
  std::vector<LightDesc> placed_lights_;  // desc.lights, with the axes of model-carried lights in their own frames
  std::unique_ptr<Renderer> renderer_;
  std::unique_ptr<Pipeline> pipeline_;
  int pooled_passes_ = 0;
  mutable std::mutex pooled_mutex_;
  mutable std::unique_ptr<Frame> pooled_;
};

}  // namespace tof
