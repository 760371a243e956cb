#pragma once
// Output formats (--format, docs/output.md): each one says which files a frame makes
// and writes them, every file atomically. Add a format by adding a file under
// src/io/formats/ and one line to its registration.cpp.
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "tof/core/frame.h"
#include "tof/render/lens.h"

namespace tof {

// The camera's pose at a time: 4 x 4 from the OpenCV camera frame (x right, y down, z forward)
// to world coordinates.
using CameraPath = std::function<Eigen::Matrix4d(double time_s)>;

// Where and when a frame was taken, for formats whose files stand alone (EXR headers).
struct FrameCamera {
  double start_time_s = 0;  // the frame's first exposure
  double gt_time_s = 0;     // the ground truth's time (the middle of the acquisition)
  Eigen::Matrix4d camera_to_world = Eigen::Matrix4d::Identity();  // OpenCV camera frame (x right, y down, z forward)
};

// What a format may need to know about the run.
struct ExportContext {
  std::string root;                    // the output directory
  std::vector<std::string> channels;   // the selected channels (--channels)
  std::vector<std::string> available;  // every channel a rendered frame holds
  const Lens* lens = nullptr;          // each pixel's ray (point clouds)
  double unambiguous_range_m = 0;      // c / (2 f): the scale of distance previews
  // Optional (null: the files carry no camera): the frame's times and pose, the unit of the
  // phase and tap channels ("electrons" or "DN"), and the frame rate.
  std::function<FrameCamera(int frame_index)> camera_of;
  CameraPath camera_to_world;  // at any time (meta.json's per-frame and per-exposure poses)
  std::string phase_unit = "electrons";
  double frame_rate_hz = 0;
  // The formats' options as given, "FORMAT.KEY=VALUE" (--format-option); checked against the
  // formats' declarations when the output directory is built.
  std::vector<std::string> format_options;
};

class OutputFormat {
 public:
  virtual ~OutputFormat() = default;
  // Folders under the root the format writes into, created before the first frame.
  virtual std::vector<std::string> folders() const = 0;
  // Every file frame `frame_index` produces, relative to the root (--resume skips a frame
  // whose files all exist).
  virtual std::vector<std::string> files(int frame_index) const = 0;
  // Writes them. Called on writer threads; concurrent calls get different frames.
  virtual void write(const Frame& frame) const = 0;
};

// An option a format declares (--format-option FORMAT.KEY=VALUE): a word from `values`, or
// an integer in [min, max] when `values` is empty.
struct FormatOption {
  std::string name;
  std::string default_value;
  std::vector<std::string> values;
  int min = 0, max = 0;
  std::string summary;  // for --help and the docs
};

// One format's options, KEY -> VALUE, every declared option present (its default when not given).
using FormatOptions = std::map<std::string, std::string>;

struct FormatInfo {
  std::string name;
  std::string summary;  // for --help and the docs
  // Builds the format for a run; throws InputError when the run cannot give it what it needs
  // (e.g. ply without a distance channel).
  std::function<std::unique_ptr<OutputFormat>(const ExportContext&, const FormatOptions&)> make;
  std::vector<FormatOption> options;
};

// Every format, in the order --help lists them.
const std::vector<FormatInfo>& output_formats();
const FormatInfo* find_format(const std::string& name);

// The options of each of `formats` from `given` ("FORMAT.KEY=VALUE"), defaults filled in.
// Throws InputError for an unknown format or key (with a did-you-mean), a format not among
// `formats`, or a value the option does not take.
std::map<std::string, FormatOptions> resolve_format_options(const std::vector<std::string>& formats,
                                                            const std::vector<std::string>& given);
// The resolved options that differ from their defaults, as "FORMAT.KEY" -> VALUE (what
// meta.json records: a run with an explicit default is the same run as one without).
std::map<std::string, std::string> non_default_format_options(const std::map<std::string, FormatOptions>& resolved);

// "<folder>/<frame:06d>.<extension>" relative to the root.
std::string frame_file(const std::string& folder, int frame_index, const std::string& extension);

}  // namespace tof
