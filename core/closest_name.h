#pragma once

// "Did you mean" hints: the name of a list closest to a misspelt one (a prediction folder named
// after the segment instead of the sequence id, a method.json key typed "adaptor").

#include <string>
#include <vector>

namespace ssme {

// The Levenshtein distance of a and b (insertions, deletions, substitutions of bytes).
size_t EditDistance(const std::string& a, const std::string& b);

// The candidate of smallest EditDistance to `name` (the first of equals in list order); "" when
// `candidates` is empty.
std::string ClosestName(const std::string& name, const std::vector<std::string>& candidates);

}  // namespace ssme
