#include "tof/io/output.h"

#include <filesystem>

#include <fmt/format.h>

#include "tof/core/error.h"
#include "tof/core/text.h"
#include "tof/io/atomic_file.h"

namespace tof {
namespace fs = std::filesystem;

OutputDirectory::OutputDirectory(ExportContext context, const std::vector<std::string>& formats)
    : context_(std::move(context)) {
  std::vector<std::string> known;
  for (const FormatInfo& f : output_formats()) known.push_back(f.name);
  if (formats.empty()) throw InputError("--format: the list is empty");
  std::vector<std::string> seen;
  for (const auto& name : formats) {
    const FormatInfo* info = find_format(name);
    if (!info)
      throw InputError(fmt::format("--format: unknown format '{}'{}; known: {}", name, did_you_mean(name, known),
                                   fmt::join(known, ", ")));
    if (std::find(seen.begin(), seen.end(), name) != seen.end()) continue;
    seen.push_back(name);
    formats_.push_back(info->make(context_));
  }
}

OutputDirectory::OutputDirectory(std::string root, std::vector<std::string> channels)
    : OutputDirectory(ExportContext{std::move(root), channels, channels}, {"npy"}) {}

void OutputDirectory::prepare() const {
  std::vector<fs::path> folders = {fs::path(context_.root)};
  for (const auto& format : formats_)
    for (const auto& folder : format->folders()) folders.push_back(fs::path(context_.root) / folder);
  for (const auto& folder : folders) {
    std::error_code ec;
    fs::create_directories(folder, ec);
    if (ec) throw RuntimeError(fmt::format("{}: cannot create the output folder: {}", folder.string(), ec.message()));
  }
}

void OutputDirectory::write_meta(const nlohmann::json& meta) const {
  write_file_atomically((fs::path(context_.root) / "meta.json").string(), meta.dump(2) + "\n");
}

void OutputDirectory::write_frame(const Frame& frame) const {
  for (const auto& name : context_.channels)
    if (!frame.channels.count(name)) throw std::logic_error("frame lacks channel " + name);
  for (const auto& format : formats_) format->write(frame);
}

std::vector<std::string> OutputDirectory::frame_files(int frame_index) const {
  std::vector<std::string> out;
  for (const auto& format : formats_)
    for (auto& f : format->files(frame_index)) out.push_back(std::move(f));
  return out;
}

bool OutputDirectory::frame_complete(int frame_index) const {
  std::error_code ec;
  for (const auto& file : frame_files(frame_index))
    if (!fs::is_regular_file(fs::path(context_.root) / file, ec)) return false;
  return true;
}

}  // namespace tof
