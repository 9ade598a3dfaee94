// The weighted median of (value, weight) pairs.
#pragma once

#include <algorithm>
#include <utility>
#include <vector>

namespace tk::rockmass {

// The smallest value whose pairs up to it hold half the total weight (0 for no pairs); sorts
// `value_weight`.
inline double WeightedMedian(std::vector<std::pair<double, double>>* value_weight) {
  if (value_weight->empty()) return 0.0;
  double total = 0;  // summed in the given order
  for (const auto& vw : *value_weight) total += vw.second;
  std::sort(value_weight->begin(), value_weight->end());
  double run = 0;
  for (const auto& [value, weight] : *value_weight) {
    run += weight;
    if (run >= 0.5 * total) return value;
  }
  return value_weight->back().first;
}

}  // namespace tk::rockmass
