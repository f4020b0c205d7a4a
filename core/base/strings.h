// String helpers shared by the config system, registries and loaders.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace nrlab {

/// Optimal-string-alignment edit distance (Levenshtein plus adjacent transpositions).
size_t edit_distance(std::string_view a, std::string_view b);

/// The candidate closest to `word` if it is plausibly a misspelling of it, else "".
std::string closest_match(std::string_view word, const std::vector<std::string>& candidates);

/// " (did you mean 'x'?)" or "" when nothing is close.
std::string did_you_mean(std::string_view word, const std::vector<std::string>& candidates);

std::string join(const std::vector<std::string>& parts, std::string_view separator);
std::vector<std::string> split(std::string_view s, char separator);
std::string_view trim(std::string_view s);
std::string to_lower(std::string_view s);
bool ends_with_ci(std::string_view s, std::string_view suffix);

}  // namespace nrlab
