#include "tof/io/output.h"

#include <filesystem>

#include <fmt/format.h>

#include "tof/core/error.h"
#include "tof/io/atomic_file.h"
#include "tof/io/npy.h"

namespace tof {
namespace fs = std::filesystem;

OutputDirectory::OutputDirectory(std::string root, std::vector<std::string> channels)
    : root_(std::move(root)), channels_(std::move(channels)) {}

void OutputDirectory::prepare() const {
  std::error_code ec;
  for (const auto& c : channels_) {
    fs::create_directories(fs::path(root_) / c, ec);
    if (ec) throw RuntimeError(fmt::format("{}: cannot create the output folder: {}", (fs::path(root_) / c).string(), ec.message()));
  }
}

void OutputDirectory::write_meta(const nlohmann::json& meta) const {
  write_file_atomically((fs::path(root_) / "meta.json").string(), meta.dump(2) + "\n");
}

std::string OutputDirectory::channel_path(const std::string& channel, int frame_index) const {
  return (fs::path(root_) / channel / fmt::format("{:06d}.npy", frame_index)).string();
}

void OutputDirectory::write_frame(const Frame& frame) const {
  for (const auto& name : channels_) {
    auto it = frame.channels.find(name);
    if (it == frame.channels.end()) throw std::logic_error("frame lacks channel " + name);
    write_file_atomically(channel_path(name, frame.index), encode_npy(it->second));
  }
}

bool OutputDirectory::frame_complete(int frame_index) const {
  std::error_code ec;
  for (const auto& name : channels_)
    if (!fs::is_regular_file(channel_path(name, frame_index), ec)) return false;
  return true;
}

}  // namespace tof
