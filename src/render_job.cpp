#include "tof/render_job.h"

#include <unistd.h>

#include <fmt/format.h>

#include "tof/core/error.h"
#include "tof/io/background_writer.h"
#include "tof/io/meta.h"
#include "tof/sensor/pipeline.h"

namespace tof {

void check_frame_fits_memory(const SceneDesc& scene) {
  const double images = scene.phase_images();
  // Per pixel: the ground truth (28 bytes), the tap sums and their channels (2 x 2 x 4 bytes
  // per phase image), the phase images (4 each), intensity, amplitude, distance, depth,
  // valid, saturated (18), and one channel's encoded copy on its way to disk (12).
  const double bytes_per_pixel = 28 + images * (16 + 4) + 18 + 12;
  const double needed = double(scene.sensor.width) * scene.sensor.height * bytes_per_pixel;
  const double physical = double(sysconf(_SC_PHYS_PAGES)) * double(sysconf(_SC_PAGE_SIZE));
  if (scene.transient) {
    // Its histogram, the channel it becomes and that channel's encoded copy: 12 bytes a bin.
    const double transient = double(scene.sensor.width) * scene.sensor.height * scene.transient->bins * 12.0;
    if (physical > 0 && needed + transient > 0.75 * physical)
      throw InputError(scene.loc("transient.bins"),
                       fmt::format("a {}x{} transient of {} bins needs {:.1f} GiB, more than this machine's "
                                   "memory allows ({:.1f} GiB): fewer bins or a smaller resolution",
                                   scene.sensor.width, scene.sensor.height, scene.transient->bins,
                                   (needed + transient) / (1 << 30), physical / (1 << 30)));
  }
  if (physical > 0 && needed > 0.75 * physical)
    throw InputError(scene.loc("sensor.resolution"),
                     fmt::format("a {}x{} frame needs {:.1f} GiB, more than this machine's memory allows ({:.1f} GiB)",
                                 scene.sensor.width, scene.sensor.height, needed / (1 << 30), physical / (1 << 30)));
}

RenderJobResult run_render_job(const Simulator& sim, const RenderJob& job) {
  check_frame_fits_memory(sim.desc());
  const std::vector<std::string> channels = job.channels.empty() ? sim.default_channels() : job.channels;
  ExportContext context = sim.export_context(job.output, channels);
  context.format_options = job.format_options;
  OutputDirectory out(context, job.formats);
  RunInfo run{sim.seed(), channels, sim.phase_unit(), job.formats, out.non_default_options(), sim.input_files()};
  run.objects = sim.object_names();
  run.stages = sim.pipeline().names();
  run.pooled_frames = sim.pooled_frames();
  // One writer per folder, and never another run's folder (held until the last file is written).
  const nlohmann::json meta_head = make_meta(sim.desc(), sim.intrinsics(), run, false);
  const FolderLock lock = out.claim(meta_head, job.lock);
  if (job.lock == FolderLock::Mode::exclusive || !out.has_meta()) out.write_meta(meta_head, sim.desc(), sim.seed());

  const auto selected = [&](const char* name) {
    return std::find(channels.begin(), channels.end(), name) != channels.end();
  };
  const FlowChannels flow{selected("flow"), selected("scene_flow")};
  RenderJobResult result;
  std::vector<int> todo;
  for (int f : job.frames)
    if (!(job.resume && out.frame_complete(f))) todo.push_back(f);
  result.skipped = int(job.frames.size() - todo.size());
  if (job.starting) job.starting(int(todo.size()));
  const auto stop = [&] { return job.stop && job.stop(); };
  BackgroundWriter writer([&](const Frame& frame) { out.write_frame(frame); }, job.writer_threads, job.queued_frames);
  for (int f : todo) {
    if (stop()) break;
    Frame frame;
    try {
      frame = sim.render(f, stop);  // stops between exposures
      if (flow.optical || flow.scene) sim.add_flow(frame, flow);
    } catch (const Cancelled&) {
      break;  // the frame in flight is dropped
    }
    if (stop()) break;
    writer.push(std::move(frame));
    result.rendered.push_back(f);
    if (job.frame_rendered) job.frame_rendered(f);
  }
  writer.finish();
  result.written = writer.written();
  result.stopped = stop();
  return result;
}

}  // namespace tof
