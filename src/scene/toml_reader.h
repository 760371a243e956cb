#pragma once
// Reads one TOML table with every key tracked: each accessor marks its key as known, and
// finish() reports the keys nobody asked for, with a did-you-mean hint (pbrt's and
// Mitsuba's rule: an unused parameter is a mistake, not something to ignore).
#include <algorithm>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <toml++/toml.h>

#include "tof/core/enum_words.h"
#include "tof/core/error.h"
#include "tof/core/source_loc.h"

namespace tof {

SourceLoc loc_of(const toml::source_region& region);
SourceLoc loc_of(const toml::node& node);

struct Range {
  double min = -1e300;
  double max = 1e300;
  bool min_open = false;  // true: value must be > min
  bool max_open = false;
  static Range positive() { return {0.0, 1e300, true, false}; }
  static Range non_negative() { return {0.0, 1e300, false, false}; }
  static Range unit() { return {0.0, 1.0, false, false}; }
  // Geometry that single-precision ray tracing resolves (docs/scene-format.md, "Limits"):
  // coordinates within a cube of 2 x 10^6 m, lengths and scale factors in [1e-6, 1e6].
  static Range coordinate() { return {-1e6, 1e6, false, false}; }
  static Range extent() { return {1e-6, 1e6, false, false}; }
  bool contains(double v) const;
  std::string describe() const;
};

// The errors of one pass over a scene, so that a file with several mistakes gets them all at
// once. While one is alive on a thread, a TableReader that finds a key of the wrong type or
// out of range records the error and goes on as if the key were not given; unknown keys are
// all recorded. Errors that leave nothing to go on with are still thrown (the pass's caller
// adds them).
class ErrorCollector {
 public:
  static constexpr size_t kMaxErrors = 20;
  ErrorCollector();
  ~ErrorCollector();
  ErrorCollector(const ErrorCollector&) = delete;
  ErrorCollector& operator=(const ErrorCollector&) = delete;
  // Records `error` with the collector active on this thread; false when there is none.
  static bool record(const InputError& error);
  void add(const InputError& error);
  // One InputError for all of them (the first's location and message, then one line each),
  // when there are any.
  void throw_if_any() const;

 private:
  std::vector<InputError> errors_;
  ErrorCollector* previous_;
};

class TableReader {
 public:
  // `prefix` is the dotted path of this table ("sensor", "object.3"); `locations` collects
  // the origin of every value read.
  TableReader(const toml::table& table, std::string prefix, SourceLoc table_loc,
              std::map<std::string, SourceLoc>& locations);

  bool has(const std::string& key) const;
  const toml::node* node(const std::string& key);  // marks key as known

  double number(const std::string& key, double fallback, Range range = {});
  std::optional<double> optional_number(const std::string& key, Range range = {});
  long long integer(const std::string& key, long long fallback, long long min, long long max);
  bool boolean(const std::string& key, bool fallback);
  std::optional<bool> optional_boolean(const std::string& key);
  std::string string(const std::string& key, const std::string& fallback, const std::vector<std::string>& allowed = {});
  std::optional<std::string> optional_string(const std::string& key, const std::vector<std::string>& allowed = {});
  // A word of EnumWords<E> (scene_desc.h) as its enum value; `fallback` when absent.
  template <class E>
  E word(const std::string& key, E fallback) {
    const std::vector<std::string> words(EnumWords<E>::names.begin(), EnumWords<E>::names.end());
    const std::string w = string(key, words[size_t(fallback)], words);
    return E(std::find(words.begin(), words.end(), w) - words.begin());
  }
  // A fixed-length array of numbers.
  std::vector<double> numbers(const std::string& key, size_t count, Range range = {});
  // A fixed-length array of integers.
  std::optional<std::vector<long long>> optional_integers(const std::string& key, size_t count, long long min,
                                                          long long max);
  std::optional<std::vector<double>> optional_numbers(const std::string& key, size_t count, Range range = {});
  const toml::table* optional_table(const std::string& key);
  const toml::array* optional_array(const std::string& key);

  // Declares keys that are valid but read elsewhere.
  void accept(const std::string& key);

  // Every key not asked for so far whose value is a (finite) number, read with its location:
  // keys that a registry declares and checks when the scene is built (a material's
  // parameters), as a [[pipeline]] table's are. Other keys stay unknown to finish().
  std::map<std::string, double> remaining_numbers();

  // Throws on the first key that was never asked for (with an ErrorCollector: records each).
  void finish() const;

  std::string path(const std::string& key) const;
  const std::string& prefix() const { return prefix_; }
  SourceLoc loc(const std::string& key) const;
  const SourceLoc& table_loc() const { return table_loc_; }
  const toml::table& table() const { return table_; }

 private:
  double as_number(const toml::node& n, const std::string& key, Range range);
  // The accessors' checks, throwing; the public accessors record their errors instead when an
  // ErrorCollector is active.
  template <class T, class Read>
  T recovering(T fallback, Read&& read);
  std::optional<double> optional_number_or_throw(const std::string& key, Range range);
  long long integer_or_throw(const std::string& key, long long fallback, long long min, long long max);
  std::optional<bool> optional_boolean_or_throw(const std::string& key);
  std::optional<std::string> optional_string_or_throw(const std::string& key, const std::vector<std::string>& allowed);
  std::optional<std::vector<double>> optional_numbers_or_throw(const std::string& key, size_t count, Range range);
  std::optional<std::vector<long long>> optional_integers_or_throw(const std::string& key, size_t count, long long min,
                                                                   long long max);
  void remember(const std::string& key, const toml::node& n);

  const toml::table& table_;
  std::string prefix_;
  SourceLoc table_loc_;
  std::map<std::string, SourceLoc>& locations_;
  std::vector<std::string> known_;
};

// "a number", "a string" ... for messages.
std::string describe_type(const toml::node& n);
// The number in a node (integer or float); nullopt for other types.
std::optional<double> number_of(const toml::node& n);
// Throws unless the value is finite.
double require_finite(double v, const SourceLoc& loc, const std::string& key);

}  // namespace tof
