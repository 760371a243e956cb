#include "tof/sensor/registry.h"

#include "tof/render/sample_buffer.h"

#include <fmt/format.h>

#include "tof/core/error.h"

namespace tof {

double StageParams::number(const std::string& name) const {
  auto it = values.find(name);
  if (it == values.end()) throw std::logic_error("stage parameter not declared: " + name);
  return it->second;
}

double StageParams::sensor_value(const std::string& key) const {
  auto it = sensor.find(key);
  if (it == sensor.end()) throw std::logic_error("sensor key not declared by the stage: " + key);
  return it->second;
}

const std::string& StageParams::text(const std::string& name) const {
  auto it = texts.find(name);
  if (it == texts.end()) throw std::logic_error("stage text parameter not declared: " + name);
  return it->second;
}

StageRegistry& StageRegistry::global() {
  static StageRegistry* registry = [] {
    auto* r = new StageRegistry;
    register_builtin_stages(*r);
    return r;
  }();
  return *registry;
}

void StageRegistry::add(StageInfo info, SampleFactory factory) {
  info.kind = StageKind::sample;
  const std::string name = info.name;
  entries_.add(name, Entry{std::move(info), std::move(factory), nullptr});
}

void StageRegistry::add(StageInfo info, PixelFactory factory) {
  info.kind = StageKind::pixel;
  const std::string name = info.name;
  entries_.add(name, Entry{std::move(info), nullptr, std::move(factory)});
}

void StageRegistry::replace_pixel(StageInfo info, PixelFactory factory) {
  info.kind = StageKind::pixel;
  const std::string name = info.name;
  entries_.replace(name, Entry{std::move(info), nullptr, std::move(factory)});
}

const StageInfo* StageRegistry::find(const std::string& name) const {
  const Entry* e = entries_.find(name);
  return e ? &e->info : nullptr;
}

std::vector<const StageInfo*> StageRegistry::all() const {
  std::vector<const StageInfo*> out;
  for (const std::string& name : entries_.names()) out.push_back(&entries_.at(name).info);
  return out;
}

std::unique_ptr<SampleStage> StageRegistry::make_sample(const std::string& name, const StageParams& params) const {
  return entries_.at(name).sample(params);
}

std::unique_ptr<PixelStage> StageRegistry::make_pixel(const std::string& name, const StageParams& params) const {
  return entries_.at(name).pixel(params);
}

std::string describe_stages(const StageRegistry& registry, bool markdown) {
  std::string out;
  if (markdown)
    out +=
        "# Pipeline stages\n\nGenerated from the stages' own declarations (`tofsim stages --markdown`); do not "
        "edit by hand.\n";
  for (const StageInfo* s : registry.all()) {
    const char* kind = s->kind == StageKind::sample ? "sample stage" : "pixel stage";
    if (markdown) {
      out += fmt::format("\n## `{}` ({})\n\n{}\n\n", s->name, kind, s->summary);
      out += fmt::format("- reads: {}\n- writes: {}\n",
                         s->reads.empty() ? "-" : fmt::format("`{}`", fmt::join(s->reads, "`, `")),
                         s->writes.empty() ? "-" : fmt::format("`{}`", fmt::join(s->writes, "`, `")));
      if (!s->sensor_keys.empty()) out += fmt::format("- sensor keys: `{}`\n", fmt::join(s->sensor_keys, "`, `"));
      if (!s->parameters.empty()) {
        out += "\n| parameter | unit | default | range | meaning |\n|---|---|---|---|---|\n";
        for (const auto& p : s->parameters)
          out += fmt::format("| `{}` | {} | {:g} | [{:g}, {:g}] | {} |\n", p.name, p.unit.empty() ? "-" : p.unit,
                             p.default_value, p.min, p.max, p.meaning);
      }
      for (const auto& [name, meaning] : s->text_parameters)
        out += fmt::format("- `{}` (text, required): {}\n", name, meaning);
      for (const auto& [name, meaning] : s->optional_text_parameters)
        out += fmt::format("- `{}` (text, optional): {}\n", name, meaning);
      if (s->takes_any_number) out += "- any other number in the table or in `[parameters]` is available by name\n";
      if (!s->example.empty()) out += fmt::format("\n```toml\n{}\n```\n", s->example);
    } else {
      out += fmt::format("{} ({})\n  {}\n", s->name, kind, s->summary);
      out += fmt::format("  reads: {}\n  writes: {}\n",
                         s->reads.empty() ? "-" : fmt::format("{}", fmt::join(s->reads, ", ")),
                         s->writes.empty() ? "-" : fmt::format("{}", fmt::join(s->writes, ", ")));
      if (!s->sensor_keys.empty()) out += fmt::format("  sensor keys: {}\n", fmt::join(s->sensor_keys, ", "));
      for (const auto& p : s->parameters)
        out += fmt::format("  {} [{}] = {:g}  (range {:g} .. {:g})  {}\n", p.name, p.unit.empty() ? "-" : p.unit,
                           p.default_value, p.min, p.max, p.meaning);
      for (const auto& [name, meaning] : s->text_parameters)
        out += fmt::format("  {} (text, required)  {}\n", name, meaning);
      for (const auto& [name, meaning] : s->optional_text_parameters)
        out += fmt::format("  {} (text, optional)  {}\n", name, meaning);
      out += "\n";
    }
  }
  if (markdown) {
    out +=
        "\n## Sample values\n\nWhat the gathering stage provides per sample to the sample stages (the names their "
        "`reads` use); it fills only those the pipeline's stages read.\n\n| value | unit | meaning |\n|---|---|---|\n";
    for (const SampleValueInfo& v : gathered_sample_values())
      out += fmt::format("| `{}` | {} | {} |\n", v.name, v.unit.empty() ? "-" : v.unit, v.meaning);
  }
  return out;
}

}  // namespace tof
