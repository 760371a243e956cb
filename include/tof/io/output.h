#pragma once
// The output directory of docs/output.md: OUTDIR/meta.json and each format's files
// (OUTDIR/<channel>/<frame:06d>.npy by default), every file written atomically.
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "tof/core/frame.h"
#include "tof/io/folder_lock.h"
#include "tof/io/format.h"
#include "tof/io/meta.h"

namespace tof {

class OutputDirectory {
 public:
  // Builds the named formats (--format); throws InputError for an unknown one or one that the
  // run cannot serve, before anything is written.
  OutputDirectory(ExportContext context, const std::vector<std::string>& formats);
  // npy files of `channels` only.
  OutputDirectory(std::string root, std::vector<std::string> channels);

  // Takes the folder for one run (docs/output.md) and returns its lock, to be held while the run
  // writes: creates the folder, locks it in `mode`, refuses (InputError, nothing changed) a
  // folder that holds another run's output, naming the first difference between its
  // meta.json and `meta_head` (make_meta without frames), or output files without any
  // meta.json; with an exclusive lock removes the temporary files a killed run left; creates
  // the format folders.
  FolderLock claim(const nlohmann::json& meta_head, FolderLock::Mode mode) const;
  // Creates the folders only, claiming nothing (benchmarks and tests that own their folder).
  void prepare() const;
  // Writes meta.json (atomically, streaming the frame list).
  // `head` is the one given to claim().
  void write_meta(const nlohmann::json& head, const SceneDesc& scene, uint64_t seed) const;
  // Whether the folder has a meta.json.
  bool has_meta() const;
  // Writes a frame in every format; every selected channel must be in it. Safe to call
  // concurrently for different frames.
  void write_frame(const Frame& frame) const;
  // Every file of the frame, relative to the root.
  std::vector<std::string> frame_files(int frame_index) const;
  // True when every file of the frame is on disk (what --resume skips).
  bool frame_complete(int frame_index) const;

  const std::string& root() const { return context_.root; }
  // The formats' options that differ from their defaults (RunInfo::format_options).
  const std::map<std::string, std::string>& non_default_options() const { return non_default_options_; }

 private:
  ExportContext context_;
  std::vector<std::unique_ptr<OutputFormat>> formats_;
  std::map<std::string, std::string> non_default_options_;
};

}  // namespace tof
