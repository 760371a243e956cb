#pragma once
// Small text helpers shared by the parsers and error messages.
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

std::string to_lower(std::string_view s);

// The words of `s`, split at spaces and tabs.
std::vector<std::string> split_words(std::string_view s);

}  // namespace tof
