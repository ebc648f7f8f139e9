// The reference optimum of Kvc ∈ [0, 1e6] on the oracle that tuning is measured against
// (tests/tune/test_tune_regret and benchmarks/tune_regret): a 201-point sweep, then a
// golden-section search in the bracket around the best grid point; settled runs only.
#pragma once

#include <flextune/tune/objective.hpp>

#include <algorithm>
#include <cmath>

namespace flextune_test {

/// C* (and its Kvc in *kvc_best); counts the objective's evaluations in *evaluations when
/// given. The objective is the oracle of one Kvc, or anything of one Kvc (benchmarks/
/// robust_tune: a robust objective over a dense payload grid).
inline double dense_kvc_optimum(const flextune::tune::Objective& oracle, double* kvc_best,
                                long* evaluations = nullptr) {
  const int n = 201;
  auto C = [&](double k) {
    if (evaluations) ++*evaluations;
    const flextune::tune::Evaluation e = oracle.evaluate(&k);
    return e.feasible ? e.objective : INFINITY;
  };
  double best = INFINITY;
  int best_i = 0;
  for (int i = 0; i < n; ++i) {
    const double c = C(1e6 * i / (n - 1));
    if (c < best) best = c, best_i = i;
  }
  *kvc_best = 1e6 * best_i / (n - 1);
  double a = 1e6 * std::max(0, best_i - 1) / (n - 1),
         b = 1e6 * std::min(n - 1, best_i + 1) / (n - 1);
  const double g = (std::sqrt(5.0) - 1) / 2;
  double x1 = b - g * (b - a), x2 = a + g * (b - a), f1 = C(x1), f2 = C(x2);
  for (int it = 0; it < 30; ++it) {
    if (f1 < f2) {
      b = x2, x2 = x1, f2 = f1, x1 = b - g * (b - a), f1 = C(x1);
    } else {
      a = x1, x1 = x2, f1 = f2, x2 = a + g * (b - a), f2 = C(x2);
    }
  }
  if (std::min(f1, f2) < best) *kvc_best = f1 < f2 ? x1 : x2;
  return std::min({best, f1, f2});
}

}  // namespace flextune_test
