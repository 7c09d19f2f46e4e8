// Robust statistics shared by the detector and the data checks.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

namespace vgm {

// The median (the upper one of an even count); 0 for none.
inline double Median(std::vector<double> values) {
  if (values.empty()) return 0;
  const auto mid = values.begin() + static_cast<long>(values.size() / 2);
  std::nth_element(values.begin(), mid, values.end());
  return *mid;
}

// The standard deviation a Gaussian sample's median absolute deviation implies: 1.4826 MAD.
inline double MadSigma(const std::vector<double>& values) {
  const double median = Median(values);
  std::vector<double> deviation(values.size());
  for (size_t i = 0; i < values.size(); ++i) deviation[i] = std::abs(values[i] - median);
  return 1.4826 * Median(std::move(deviation));
}

}  // namespace vgm
