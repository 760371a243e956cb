#include "tof/io/output.h"

#include <filesystem>

#include <fmt/format.h>

#include "tof/core/error.h"
#include "tof/core/text.h"
#include "tof/io/atomic_file.h"
#include "tof/io/run_identity.h"

namespace tof {
namespace fs = std::filesystem;

OutputDirectory::OutputDirectory(ExportContext context, const std::vector<std::string>& formats)
    : context_(std::move(context)) {
  std::vector<std::string> known;
  for (const FormatInfo& f : output_formats()) known.push_back(f.name);
  if (formats.empty()) throw InputError("--format: the list is empty");
  for (const auto& name : formats)
    if (!find_format(name))
      throw InputError(fmt::format("--format: unknown format '{}'{}; known: {}", name, did_you_mean(name, known),
                                   fmt::join(known, ", ")));
  const auto options = resolve_format_options(formats, context_.format_options);
  std::vector<std::string> seen;
  for (const auto& name : formats) {
    if (std::find(seen.begin(), seen.end(), name) != seen.end()) continue;
    seen.push_back(name);
    const auto own = options.find(name);
    formats_.push_back(find_format(name)->make(context_, own == options.end() ? FormatOptions{} : own->second));
  }
  non_default_options_ = non_default_format_options(options);
}

OutputDirectory::OutputDirectory(std::string root, std::vector<std::string> channels)
    : OutputDirectory(ExportContext{std::move(root), channels, channels}, {"npy"}) {}

namespace {

void create_folder(const fs::path& folder) {
  std::error_code ec;
  if (fs::is_symlink(folder, ec) && !fs::exists(folder, ec))
    throw InputError(fmt::format("{}: is a symbolic link to '{}', which does not exist", folder.string(),
                                 fs::read_symlink(folder, ec).string()));
  if (fs::exists(folder, ec) && !fs::is_directory(folder, ec))
    throw InputError(fmt::format("{}: exists and is not a folder", folder.string()));
  fs::create_directories(folder, ec);
  if (ec) throw RuntimeError(fmt::format("{}: cannot create the output folder: {}", folder.string(), ec.message()));
}

// AtomicFile's temporary names: ".<name>.tmp<pid>.<counter>".
bool is_temporary_name(const std::string& name) {
  if (name.size() < 2 || name[0] != '.') return false;
  const size_t tmp = name.rfind(".tmp");
  if (tmp == std::string::npos || tmp == 0) return false;
  const size_t dot = name.find('.', tmp + 4);
  auto digits = [](const std::string& s) {
    return !s.empty() && s.find_first_not_of("0123456789") == std::string::npos;
  };
  return dot != std::string::npos && digits(name.substr(tmp + 4, dot - tmp - 4)) && digits(name.substr(dot + 1));
}

}  // namespace

FolderLock OutputDirectory::claim(const nlohmann::json& meta_head, FolderLock::Mode mode) const {
  const fs::path root(context_.root);
  create_folder(root);
  FolderLock lock(root.string(), mode);
  std::vector<fs::path> folders;
  for (const auto& format : formats_)
    for (const auto& folder : format->folders()) folders.push_back(root / folder);

  const fs::path meta = root / "meta.json";
  std::error_code ec;
  if (fs::exists(meta, ec)) {
    nlohmann::json recorded;
    try {
      recorded = read_meta_head(meta.string());
    } catch (const RuntimeError& e) {
      throw InputError(
          fmt::format("{}: holds a meta.json tofsim cannot read ({}); choose another folder", root.string(), e.what()));
    }
    if (!recorded.contains("run"))
      throw InputError(
          fmt::format("{}: holds the output of tofsim {} (output version 1), which does not record its "
                      "run; choose another folder",
                      root.string(), recorded.value("tofsim_version", "?")));
    if (auto difference = first_difference(run_identity(recorded), run_identity(meta_head)))
      throw InputError(
          fmt::format("{}: holds the output of another run ({}); render it into another folder, or "
                      "delete this one",
                      root.string(), *difference));
  } else {
    // Output files but no meta.json: not a folder of this run (or of any tofsim run).
    for (const auto& folder : folders)
      for (const auto& entry : fs::directory_iterator(folder, ec))
        if (!is_temporary_name(entry.path().filename().string()))
          throw InputError(
              fmt::format("{}: holds {} but no meta.json, so it cannot be a folder of this run; choose "
                          "another folder",
                          root.string(), entry.path().lexically_relative(root).string()));
  }
  if (mode == FolderLock::Mode::exclusive) {
    // Nobody else writes here (the lock): every temporary file was left by a killed run.
    std::vector<fs::path> scanned = folders;
    scanned.push_back(root);
    for (const auto& folder : scanned)
      for (const auto& entry : fs::directory_iterator(folder, ec))
        if (is_temporary_name(entry.path().filename().string())) fs::remove(entry.path(), ec);
  }
  for (const auto& folder : folders) create_folder(folder);
  return lock;
}

void OutputDirectory::prepare() const {
  create_folder(fs::path(context_.root));
  for (const auto& format : formats_)
    for (const auto& folder : format->folders()) create_folder(fs::path(context_.root) / folder);
}

void OutputDirectory::write_meta(const nlohmann::json& head, const SceneDesc& scene, uint64_t seed) const {
  write_meta_file((fs::path(context_.root) / "meta.json").string(), head, scene, seed, context_.camera_to_world);
}

bool OutputDirectory::has_meta() const {
  std::error_code ec;
  return fs::is_regular_file(fs::path(context_.root) / "meta.json", ec);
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
