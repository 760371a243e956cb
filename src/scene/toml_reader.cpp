#include "toml_reader.h"

#include <algorithm>
#include <cmath>
#include <tuple>

#include <fmt/format.h>

#include "tof/core/text.h"

namespace tof {

SourceLoc loc_of(const toml::source_region& region) {
  SourceLoc loc;
  if (region.path) loc.file = *region.path;
  // Overrides have no useful line: print them as the user wrote them ("--set K=V").
  const bool from_command_line = loc.is_override();
  loc.line = from_command_line ? 0 : static_cast<int>(region.begin.line);
  loc.column = from_command_line ? 0 : static_cast<int>(region.begin.column);
  return loc;
}

SourceLoc loc_of(const toml::node& node) { return loc_of(node.source()); }

bool Range::contains(double v) const {
  if (min_open ? !(v > min) : !(v >= min)) return false;
  if (max_open ? !(v < max) : !(v <= max)) return false;
  return true;
}

std::string Range::describe() const {
  bool has_min = min > -1e299, has_max = max < 1e299;
  if (has_min && has_max) return fmt::format("in {}{:g}, {:g}{}", min_open ? "(" : "[", min, max, max_open ? ")" : "]");
  if (has_min) return fmt::format("{} {:g}", min_open ? ">" : ">=", min);
  if (has_max) return fmt::format("{} {:g}", max_open ? "<" : "<=", max);
  return "any number";
}

std::string describe_type(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::string:
      return "a string";
    case toml::node_type::integer:
      return "an integer";
    case toml::node_type::floating_point:
      return "a number";
    case toml::node_type::boolean:
      return "a boolean";
    case toml::node_type::array:
      return "an array";
    case toml::node_type::table:
      return "a table";
    case toml::node_type::date:
    case toml::node_type::time:
    case toml::node_type::date_time:
      return "a date/time";
    default:
      return "nothing";
  }
}

std::optional<double> number_of(const toml::node& n) {
  if (auto i = n.as_integer()) return static_cast<double>(i->get());
  if (auto f = n.as_floating_point()) return f->get();
  return std::nullopt;
}

double require_finite(double v, const SourceLoc& loc, const std::string& key) {
  if (!std::isfinite(v)) throw InputError(loc, fmt::format("{} must be a finite number, got {}", key, v));
  return v;
}

namespace {
thread_local ErrorCollector* active_collector = nullptr;
}  // namespace

ErrorCollector::ErrorCollector() : previous_(active_collector) { active_collector = this; }

ErrorCollector::~ErrorCollector() { active_collector = previous_; }

bool ErrorCollector::record(const InputError& error) {
  if (!active_collector) return false;
  active_collector->add(error);
  return true;
}

void ErrorCollector::add(const InputError& error) {
  if (errors_.size() < kMaxErrors) errors_.push_back(error);
}

void ErrorCollector::throw_if_any() const {
  if (errors_.empty()) return;
  // In the order of the file (overrides first: their origin has no line), as a reader reads.
  std::vector<const InputError*> sorted;
  for (const InputError& e : errors_) sorted.push_back(&e);
  std::stable_sort(sorted.begin(), sorted.end(), [](const InputError* a, const InputError* b) {
    return std::tie(a->loc().line, a->loc().column) < std::tie(b->loc().line, b->loc().column);
  });
  std::string message = sorted[0]->message();
  for (size_t i = 1; i < sorted.size(); ++i) message += std::string("\n") + sorted[i]->what();
  if (errors_.size() == kMaxErrors)
    message += "\n(and maybe more: the first " + std::to_string(kMaxErrors) + " are shown)";
  throw InputError(sorted[0]->loc(), message);
}

template <class T, class Read>
T TableReader::recovering(T fallback, Read&& read) {
  try {
    return read();
  } catch (const InputError& e) {
    if (!ErrorCollector::record(e)) throw;
    return fallback;
  }
}

std::optional<double> TableReader::optional_number(const std::string& key, Range range) {
  return recovering<std::optional<double>>(std::nullopt, [&] { return optional_number_or_throw(key, range); });
}

long long TableReader::integer(const std::string& key, long long fallback, long long min, long long max) {
  return recovering<long long>(fallback, [&] { return integer_or_throw(key, fallback, min, max); });
}

std::optional<bool> TableReader::optional_boolean(const std::string& key) {
  return recovering<std::optional<bool>>(std::nullopt, [&] { return optional_boolean_or_throw(key); });
}

std::optional<std::string> TableReader::optional_string(const std::string& key,
                                                        const std::vector<std::string>& allowed) {
  return recovering<std::optional<std::string>>(std::nullopt, [&] { return optional_string_or_throw(key, allowed); });
}

std::optional<std::vector<double>> TableReader::optional_numbers(const std::string& key, size_t count, Range range) {
  return recovering<std::optional<std::vector<double>>>(std::nullopt,
                                                        [&] { return optional_numbers_or_throw(key, count, range); });
}

std::optional<std::vector<long long>> TableReader::optional_integers(const std::string& key, size_t count,
                                                                     long long min, long long max) {
  return recovering<std::optional<std::vector<long long>>>(
      std::nullopt, [&] { return optional_integers_or_throw(key, count, min, max); });
}

TableReader::TableReader(const toml::table& table, std::string prefix, SourceLoc table_loc,
                         std::map<std::string, SourceLoc>& locations)
    : table_(table), prefix_(std::move(prefix)), table_loc_(std::move(table_loc)), locations_(locations) {}

std::string TableReader::path(const std::string& key) const { return prefix_.empty() ? key : prefix_ + "." + key; }

SourceLoc TableReader::loc(const std::string& key) const {
  if (auto n = table_.get(key)) return loc_of(*n);
  return table_loc_;
}

bool TableReader::has(const std::string& key) const { return table_.contains(key); }

void TableReader::accept(const std::string& key) {
  if (std::find(known_.begin(), known_.end(), key) == known_.end()) known_.push_back(key);
}

std::map<std::string, double> TableReader::remaining_numbers() {
  std::map<std::string, double> out;
  for (auto&& [k, v] : table_) {
    const std::string key(k.str());
    if (std::find(known_.begin(), known_.end(), key) != known_.end()) continue;
    const std::optional<double> value = number_of(v);
    if (!value) continue;
    require_finite(*value, loc_of(v), path(key));
    accept(key);
    remember(key, v);
    out[key] = *value;
  }
  return out;
}

void TableReader::remember(const std::string& key, const toml::node& n) { locations_[path(key)] = loc_of(n); }

const toml::node* TableReader::node(const std::string& key) {
  accept(key);
  const toml::node* n = table_.get(key);
  if (n) remember(key, *n);
  return n;
}

double TableReader::as_number(const toml::node& n, const std::string& key, Range range) {
  auto v = number_of(n);
  if (!v) throw InputError(loc_of(n), fmt::format("{} must be a number, got {}", path(key), describe_type(n)));
  require_finite(*v, loc_of(n), path(key));
  if (!range.contains(*v))
    throw InputError(loc_of(n), fmt::format("{} must be {}, got {:g}", path(key), range.describe(), *v));
  return *v;
}

double TableReader::number(const std::string& key, double fallback, Range range) {
  auto v = optional_number(key, range);
  return v ? *v : fallback;
}

std::optional<double> TableReader::optional_number_or_throw(const std::string& key, Range range) {
  const toml::node* n = node(key);
  if (!n) return std::nullopt;
  return as_number(*n, key, range);
}

long long TableReader::integer_or_throw(const std::string& key, long long fallback, long long min, long long max) {
  const toml::node* n = node(key);
  if (!n) return fallback;
  long long v = 0;
  if (auto i = n->as_integer()) {
    v = i->get();
  } else if (auto f = n->as_floating_point(); f && std::isfinite(f->get()) && std::floor(f->get()) == f->get()) {
    // 2.0 is a fine way to write 2; a value beyond the range is refused before it is converted.
    if (f->get() < double(min) || f->get() > double(max))
      throw InputError(loc_of(*n), fmt::format("{} must be in [{}, {}], got {:g}", path(key), min, max, f->get()));
    v = static_cast<long long>(f->get());
  } else {
    throw InputError(loc_of(*n), fmt::format("{} must be an integer, got {}", path(key), describe_type(*n)));
  }
  if (v < min || v > max)
    throw InputError(loc_of(*n), fmt::format("{} must be in [{}, {}], got {}", path(key), min, max, v));
  return v;
}

bool TableReader::boolean(const std::string& key, bool fallback) {
  auto v = optional_boolean(key);
  return v ? *v : fallback;
}

std::optional<bool> TableReader::optional_boolean_or_throw(const std::string& key) {
  const toml::node* n = node(key);
  if (!n) return std::nullopt;
  auto b = n->as_boolean();
  if (!b) throw InputError(loc_of(*n), fmt::format("{} must be true or false, got {}", path(key), describe_type(*n)));
  return b->get();
}

std::string TableReader::string(const std::string& key, const std::string& fallback,
                                const std::vector<std::string>& allowed) {
  // A fallback that is no allowed value means the caller needs one of them: nothing to go on with.
  const bool can_go_on = allowed.empty() || std::find(allowed.begin(), allowed.end(), fallback) != allowed.end();
  auto v = can_go_on ? optional_string(key, allowed) : optional_string_or_throw(key, allowed);
  return v ? *v : fallback;
}

std::optional<std::string> TableReader::optional_string_or_throw(const std::string& key,
                                                                 const std::vector<std::string>& allowed) {
  const toml::node* n = node(key);
  if (!n) return std::nullopt;
  auto s = n->as_string();
  if (!s) throw InputError(loc_of(*n), fmt::format("{} must be a string, got {}", path(key), describe_type(*n)));
  std::string v = s->get();
  if (!allowed.empty() && std::find(allowed.begin(), allowed.end(), v) == allowed.end())
    throw InputError(loc_of(*n), not_one_of(path(key), v, allowed));
  return v;
}

std::vector<double> TableReader::numbers(const std::string& key, size_t count, Range range) {
  auto v = optional_numbers_or_throw(key, count, range);
  if (!v) throw InputError(table_loc_, fmt::format("{} is required", path(key)));
  return *v;
}

std::optional<std::vector<double>> TableReader::optional_numbers_or_throw(const std::string& key, size_t count,
                                                                          Range range) {
  const toml::node* n = node(key);
  if (!n) return std::nullopt;
  auto a = n->as_array();
  if (!a || a->size() != count)
    throw InputError(loc_of(*n), fmt::format("{} must be an array of {} numbers, got {}", path(key), count,
                                             a ? fmt::format("{} elements", a->size()) : describe_type(*n)));
  std::vector<double> out;
  for (size_t i = 0; i < count; ++i) {
    const toml::node& e = *a->get(i);
    auto v = number_of(e);
    if (!v) throw InputError(loc_of(e), fmt::format("{}[{}] must be a number, got {}", path(key), i, describe_type(e)));
    require_finite(*v, loc_of(e), fmt::format("{}[{}]", path(key), i));
    if (!range.contains(*v))
      throw InputError(loc_of(e), fmt::format("{}[{}] must be {}, got {:g}", path(key), i, range.describe(), *v));
    out.push_back(*v);
  }
  return out;
}

std::optional<std::vector<long long>> TableReader::optional_integers_or_throw(const std::string& key, size_t count,
                                                                              long long min, long long max) {
  const toml::node* n = node(key);
  if (!n) return std::nullopt;
  auto a = n->as_array();
  if (!a || a->size() != count)
    throw InputError(loc_of(*n), fmt::format("{} must be an array of {} integers, got {}", path(key), count,
                                             a ? fmt::format("{} elements", a->size()) : describe_type(*n)));
  std::vector<long long> out;
  for (size_t i = 0; i < count; ++i) {
    const toml::node& e = *a->get(i);
    auto v = e.as_integer();
    if (!v)
      throw InputError(loc_of(e), fmt::format("{}[{}] must be an integer, got {}", path(key), i, describe_type(e)));
    if (v->get() < min || v->get() > max)
      throw InputError(loc_of(e), fmt::format("{}[{}] must be in [{}, {}], got {}", path(key), i, min, max, v->get()));
    out.push_back(v->get());
  }
  return out;
}

const toml::table* TableReader::optional_table(const std::string& key) {
  const toml::node* n = node(key);
  if (!n) return nullptr;
  auto t = n->as_table();
  if (!t) throw InputError(loc_of(*n), fmt::format("{} must be a table, got {}", path(key), describe_type(*n)));
  return t;
}

const toml::array* TableReader::optional_array(const std::string& key) {
  const toml::node* n = node(key);
  if (!n) return nullptr;
  auto a = n->as_array();
  if (!a) throw InputError(loc_of(*n), fmt::format("{} must be an array, got {}", path(key), describe_type(*n)));
  return a;
}

// The first origin found in a subtree: tables created on the way to a `--set` value have
// none of their own, but the value inside them does.
static SourceLoc first_origin(const toml::node& n) {
  if (n.source().path) return loc_of(n);
  if (auto t = n.as_table())
    for (auto&& [k, v] : *t)
      if (SourceLoc l = first_origin(v); !l.empty()) return l;
  if (auto a = n.as_array())
    for (const auto& e : *a)
      if (SourceLoc l = first_origin(e); !l.empty()) return l;
  return {};
}

void TableReader::finish() const {
  for (auto&& [k, v] : table_) {
    std::string key(k.str());
    if (std::find(known_.begin(), known_.end(), key) != known_.end()) continue;
    SourceLoc where = k.source().path ? loc_of(k.source()) : first_origin(v);
    const InputError error(where, fmt::format("unknown key '{}'{}", path(key), did_you_mean(key, known_)));
    if (!ErrorCollector::record(error)) throw error;  // else every unknown key of the table is said
  }
}

}  // namespace tof
