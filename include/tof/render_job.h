#pragma once
// A whole render into an output folder, as one library call: check that a frame fits in
// memory, claim the folder (never another run's, never beside a running render), write
// meta.json, render the frames that are not complete yet and hand them to background writers.
// `tofsim render` and the Python module's write_frames (and so render_on_dask) run it.
#include <functional>
#include <string>
#include <vector>

#include "tof/io/output.h"
#include "tof/simulator.h"

namespace tof {

// A frame's buffers must fit in memory, else it is bad input (InputError at
// sensor.resolution or transient.bins), found before any work rather than as an allocation
// failure halfway through.
void check_frame_fits_memory(const SceneDesc& scene);

struct RenderJob {
  std::string output;                 // the output folder (created when missing)
  std::vector<int> frames;            // what to render, in order
  std::vector<std::string> channels;  // empty: the simulator's default channels
  std::vector<std::string> formats = {"npy"};
  std::vector<std::string> format_options;  // "FORMAT.KEY=VALUE" (--format-option)
  bool resume = false;                      // skip frames whose files are all complete
  // exclusive: one render per folder (tofsim render); shared: several processes write
  // disjoint frames side by side (render_on_dask), and meta.json is written when missing.
  FolderLock::Mode lock = FolderLock::Mode::exclusive;
  int writer_threads = 2;  // encoding and the disk overlap the next frame's rendering
  int queued_frames = 2;
  std::function<bool()> stop;                     // asked between frames and exposures; true stops the job
  std::function<void(int frames)> starting;       // once the folder is claimed: how many frames will render
  std::function<void(int frame)> frame_rendered;  // after each frame is handed to the writers
};

struct RenderJobResult {
  std::vector<int> rendered;  // in order
  int skipped = 0;            // complete already (resume)
  int written = 0;            // frames whose files are all on disk
  bool stopped = false;       // `stop` said so; every file written is complete
};

// Throws InputError before the folder changes (memory, channels, formats, the folder's
// identity), and the writers' errors (a full disk) after finishing what can be finished.
RenderJobResult run_render_job(const Simulator& sim, const RenderJob& job);

}  // namespace tof
