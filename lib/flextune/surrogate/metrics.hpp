// Fit metrics of DESIGN §5.
#pragma once

#include <vector>

namespace flextune::surrogate {

/// NMSE = Σ(y − ŷ)² / Σ(y − ȳ)², ȳ the mean of the targets y. Throws
/// std::invalid_argument when the sizes differ, there are no values, or y is constant.
double nmse(const std::vector<double>& y, const std::vector<double>& y_hat);

/// Pearson's correlation coefficient of y and ŷ; throws std::invalid_argument when the
/// sizes differ, fewer than two values, or either is constant.
double pearson_r(const std::vector<double>& y, const std::vector<double>& y_hat);

}  // namespace flextune::surrogate
