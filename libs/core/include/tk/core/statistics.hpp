// Small statistics shared by the domain libraries.
#pragma once

#include <algorithm>
#include <cstddef>
#include <vector>

namespace tk::core {

// The median by selection (O(n)): for an even count the upper of the two middle values (element
// n/2 in sorted order); 0 for no values.
inline double Median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  const auto mid = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), mid, values.end());
  return *mid;
}

// The p-quantile by selection (O(n)): element floor(p (n - 1)) in sorted order, p in [0, 1];
// `values` must not be empty.
inline double Percentile(std::vector<double> values, double p) {
  const std::size_t k = std::min(values.size() - 1, static_cast<std::size_t>(p * static_cast<double>(values.size() - 1)));
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k), values.end());
  return values[k];
}

}  // namespace tk::core
