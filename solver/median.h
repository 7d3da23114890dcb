// The median of a sample (the upper one of an even count: v[n / 2] after
// nth_element); 0 when empty. The solve's robust figures use it.
#pragma once

#include <algorithm>
#include <vector>

namespace pt {

inline double MedianOf(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

}  // namespace pt
