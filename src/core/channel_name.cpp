#include "tof/core/channel_name.h"

#include <fmt/format.h>

#include "tof/core/channel_id.h"

namespace tof {
namespace {

bool letter(char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_'; }
bool digit(char c) { return c >= '0' && c <= '9'; }

}  // namespace

bool is_channel_name(const std::string& name) { return channel_name_problem(name).empty(); }

std::string channel_name_problem(const std::string& name) {
  std::string body = name;
  if (is_indexed_pattern(body)) body.resize(body.size() - 3);
  if (body.empty()) return "a channel name must not be empty";
  if (name.size() > 64) return fmt::format("channel name '{}...' is longer than 64 characters", name.substr(0, 64));
  if (!letter(body[0]))
    return fmt::format(
        "channel name '{}' must start with a letter or '_' (it names files: letters, digits and "
        "'_' only)",
        name);
  for (char c : body)
    if (!letter(c) && !digit(c))
      return fmt::format("channel name '{}' may hold only letters, digits and '_' (it names files; no paths)", name);
  return "";
}

}  // namespace tof
