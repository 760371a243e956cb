#pragma once
// The output directory of CONTRACT.md section 4: OUTDIR/meta.json and
// OUTDIR/<channel>/<frame:06d>.npy, every file written atomically.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "tof/core/frame.h"

namespace tof {

class OutputDirectory {
 public:
  OutputDirectory(std::string root, std::vector<std::string> channels);

  // Creates the folders; throws RuntimeError when it cannot.
  void prepare() const;
  void write_meta(const nlohmann::json& meta) const;
  // Writes the selected channels of a frame; every one must be present in it.
  void write_frame(const Frame& frame) const;
  // True when every selected channel of the frame is on disk (what --resume skips).
  bool frame_complete(int frame_index) const;

  std::string channel_path(const std::string& channel, int frame_index) const;
  const std::string& root() const { return root_; }

 private:
  std::string root_;
  std::vector<std::string> channels_;
};

}  // namespace tof
