// The output formats, in the order --help lists them: one file per format beside this one.
#include "tof/io/format.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cstdlib>

#include "tof/core/error.h"
#include "tof/core/registry.h"
#include "tof/core/text.h"

namespace tof {

FormatInfo npy_format();
FormatInfo npz_format();
FormatInfo exr_format();
FormatInfo png16_format();
FormatInfo ply_format();
FormatInfo preview_format();

namespace {

const Registry<FormatInfo>& format_registry() {
  static const Registry<FormatInfo> registry = [] {
    Registry<FormatInfo> r("output format");
    for (FormatInfo f : {npy_format(), npz_format(), exr_format(), png16_format(), ply_format(), preview_format()})
      r.add(f.name, f);
    return r;
  }();
  return registry;
}

}  // namespace

const std::vector<FormatInfo>& output_formats() {
  static const std::vector<FormatInfo> formats = [] {
    std::vector<FormatInfo> out;
    for (const std::string& name : format_registry().names_in_order()) out.push_back(format_registry().at(name));
    return out;
  }();
  return formats;
}

const FormatInfo* find_format(const std::string& name) { return format_registry().find(name); }

std::map<std::string, FormatOptions> resolve_format_options(const std::vector<std::string>& formats,
                                                            const std::vector<std::string>& given) {
  std::map<std::string, FormatOptions> resolved;
  for (const std::string& name : formats)
    if (const FormatInfo* info = find_format(name))
      for (const FormatOption& o : info->options) resolved[name][o.name] = o.default_value;
  for (const std::string& text : given) {
    const auto dot = text.find('.'), eq = text.find('=');
    if (dot == std::string::npos || eq == std::string::npos || dot > eq)
      throw InputError(fmt::format("--format-option {}: expected FORMAT.KEY=VALUE, e.g. exr.pixel_type=half", text));
    const std::string format = text.substr(0, dot), key = text.substr(dot + 1, eq - dot - 1),
                      value = text.substr(eq + 1);
    const FormatInfo* info = find_format(format);
    if (!info) {
      std::vector<std::string> known;
      for (const FormatInfo& f : output_formats()) known.push_back(f.name);
      throw InputError(
          fmt::format("--format-option {}: unknown format '{}'{}", text, format, did_you_mean(format, known)));
    }
    if (std::find(formats.begin(), formats.end(), format) == formats.end())
      throw InputError(fmt::format("--format-option {}: format {} is not written (add it to --format)", text, format));
    const FormatOption* option = nullptr;
    std::vector<std::string> keys;
    for (const FormatOption& o : info->options) {
      keys.push_back(o.name);
      if (o.name == key) option = &o;
    }
    if (!option)
      throw InputError(fmt::format(
          "--format-option {}: {} has {}{}", text, format,
          keys.empty() ? "no options" : fmt::format("no option '{}'", key),
          keys.empty() ? "" : did_you_mean(key, keys) + fmt::format("; it has: {}", fmt::join(keys, ", "))));
    if (option->values.empty()) {
      char* end = nullptr;
      const long v = std::strtol(value.c_str(), &end, 10);
      if (value.empty() || *end != 0 || v < option->min || v > option->max)
        throw InputError(fmt::format("--format-option {}: {}.{} must be an integer in [{}, {}]", text, format, key,
                                     option->min, option->max));
    } else if (std::find(option->values.begin(), option->values.end(), value) == option->values.end()) {
      throw InputError(fmt::format("--format-option {}: {}.{} must be one of {}{}", text, format, key,
                                   fmt::join(option->values, ", "), did_you_mean(value, option->values)));
    }
    resolved[format][key] = value;
  }
  return resolved;
}

std::map<std::string, std::string> non_default_format_options(const std::map<std::string, FormatOptions>& resolved) {
  std::map<std::string, std::string> out;
  for (const auto& [format, options] : resolved)
    for (const FormatOption& o : find_format(format)->options)
      if (options.at(o.name) != o.default_value) out[format + "." + o.name] = options.at(o.name);
  return out;
}

std::string frame_file(const std::string& folder, int frame_index, const std::string& extension) {
  return fmt::format("{}/{:06d}.{}", folder, frame_index, extension);
}

}  // namespace tof
