// A smooth two-input test problem for the trainers: C = exp(f(a, b)),
// f = sin(2a) + 0.5 b² − 0.3 a b on a ∈ [−1, 1], b ∈ [0, 2]; optionally "unstable"
// (criterion inf) where a + b > 2.2, as a stand-in for a stability boundary.
#pragma once

#include <flextune/data/dataset.hpp>
#include <flextune/data/design.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace flextune_test {

inline double smooth_log_c(double a, double b) {
  return std::sin(2 * a) + 0.5 * b * b - 0.3 * a * b;
}

inline flextune::data::Dataset smooth_dataset(std::size_t n, flextune::data::DesignKind design,
                                              unsigned long long seed, bool with_unstable) {
  flextune::data::Dataset d;
  d.domain.variables = {{"a", -1.0, 1.0, ""}, {"b", 0.0, 2.0, ""}};
  d.source = "smooth";
  for (const auto& u : flextune::data::unit_design(design, n, 2, seed)) {
    const double a = -1.0 + 2.0 * u[0], b = 2.0 * u[1];
    const bool stable = !(with_unstable && a + b > 2.2);
    d.inputs.push_back({a, b});
    d.criterion.push_back(stable ? std::exp(smooth_log_c(a, b))
                                 : std::numeric_limits<double>::infinity());
    d.stable.push_back(stable ? 1 : 0);
    d.index.push_back(static_cast<std::int64_t>(d.inputs.size()) - 1);
  }
  return d;
}

/// Two metric columns on the smooth problem, shaped like the arm's: settling_time_s =
/// 2 + a + 0.5 b² s, +inf (not settled) where b > 1.8; overshoot_percent = max(0, 8 (a − 0.2)
/// + 2 b − 1) %, 0 over about a third of the box. Unstable rows hold NaN in both (what a
/// diverged run may leave).
inline double smooth_settling(double a, double b) {
  return b > 1.8 ? std::numeric_limits<double>::infinity() : 2 + a + 0.5 * b * b;
}
inline double smooth_overshoot(double a, double b) {
  return std::max(0.0, 8 * (a - 0.2) + 2 * b - 1);
}
inline void add_smooth_metrics(flextune::data::Dataset& d) {
  d.metric_names = {"settling_time_s", "overshoot_percent"};
  d.metric_values.assign(2, {});
  for (std::size_t r = 0; r < d.size(); ++r) {
    const double a = d.inputs[r][0], b = d.inputs[r][1];
    const double nan = std::numeric_limits<double>::quiet_NaN();
    d.metric_values[0].push_back(d.stable[r] ? smooth_settling(a, b) : nan);
    d.metric_values[1].push_back(d.stable[r] ? smooth_overshoot(a, b) : nan);
  }
}

}  // namespace flextune_test
