#pragma once
// Small text helpers shared by the parsers and error messages.
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace tof {

// Edit distance (insertions, deletions, substitutions), case-sensitive.
int edit_distance(std::string_view a, std::string_view b);

// The closest candidate to `word`: one that starts with it and "_" (fov: fov_deg), else the
// nearest by edit distance, or "" when none is close enough to be a plausible typo.
std::string closest_match(std::string_view word, const std::vector<std::string>& candidates);

// " (did you mean 'x'?)" or "" when there is no close candidate.
std::string did_you_mean(std::string_view word, const std::vector<std::string>& candidates);
// "WHAT must be one of 'a', 'b', got 'VALUE' (did you mean 'a'?)": the message for a name
// that is not one of `allowed`.
std::string not_one_of(std::string_view what, std::string_view value, const std::vector<std::string>& allowed);

std::string to_lower(std::string_view s);

// The words of `s`, split at spaces and tabs.
std::vector<std::string> split_words(std::string_view s);

// `s` as a decimal number of digits only ("12"), or nullopt for anything else: empty, a sign,
// spaces, or a value beyond uint64_t (an index of 30 digits matches nothing rather than throws).
std::optional<uint64_t> parse_decimal(std::string_view s);

}  // namespace tof
