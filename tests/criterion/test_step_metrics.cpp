// DESIGN §9's metrics on synthetic sampled responses whose values are computed by hand.
#include <flextune/criterion/step_metrics.hpp>

#include "check.hpp"

#include <cmath>
#include <vector>

using flextune::criterion::step_metrics;
using flextune::criterion::StepMetrics;
using flextune::criterion::StepMetricsAccumulator;

namespace {

std::vector<double> times(std::size_t n) {
  std::vector<double> t(n);
  for (std::size_t i = 0; i < n; ++i) t[i] = static_cast<double>(i);
  return t;
}

std::vector<double> scaled(std::vector<double> v, double factor) {
  for (double& x : v) x *= factor;
  return v;
}

}  // namespace

int main() {
  // A ramp θ = t/4 up to θref = 1, then held: 10 % at t = 0.4 and 90 % at t = 3.6 (both
  // between samples, by linear interpolation); the last sample outside the 2 % band is
  // t = 3 (θ = 0.75); no overshoot; no error at the end.
  {
    const std::vector<double> theta = {0, 0.25, 0.5, 0.75, 1, 1, 1, 1};
    const std::vector<double> u(theta.size(), 0.0);
    const StepMetrics m = step_metrics(times(theta.size()), theta, u, 1.0);
    CHECK_NEAR(m.rise_time_s, 3.2, 1e-12, 0);
    CHECK(m.settling_time_s == 3.0);
    CHECK(m.settled());
    CHECK(m.overshoot_percent == 0.0);
    CHECK(m.final_error_rad == 0.0);
    CHECK(std::isnan(m.peak_tip_deflection_m));  // no deflection given
  }
  // Overshoot to 1.2 (20 %), back to 0.95 (still outside the band, |e| = 0.05), then inside:
  // settling at t = 3; 10 % at 0.1/0.5 = 0.2 s, 90 % at 1 + 0.4/0.7 s.
  const std::vector<double> overshooting = {0, 0.5, 1.2, 0.95, 1.01, 1.0, 0.99};
  const std::vector<double> u = {3, -7, 2, 1, 0, 0, 0};
  const std::vector<double> delta = {0, -0.02, 0.01, 0.005, 0, 0, 0};
  {
    const StepMetrics m = step_metrics(times(7), overshooting, u, delta, 1.0);
    CHECK_NEAR(m.overshoot_percent, 20.0, 1e-12, 0);
    CHECK(m.settling_time_s == 3.0);
    CHECK_NEAR(m.rise_time_s, 1 + 0.4 / 0.7 - 0.2, 1e-12, 0);
    CHECK(m.peak_abs_command_V == 7.0);             // |u|, the negative peak
    CHECK(m.peak_tip_deflection_m == 0.02);         // |δ|, the negative peak
    CHECK_NEAR(m.final_error_rad, 0.01, 1e-12, 0);  // |e(ts)|: positive though θ < θref
  }
  // The mirror image (θref < 0) has the same metrics: the §9 formulas divide by θref.
  {
    const StepMetrics m = step_metrics(times(7), scaled(overshooting, -2.0), u, delta, -2.0);
    CHECK_NEAR(m.overshoot_percent, 20.0, 1e-12, 0);
    CHECK(m.settling_time_s == 3.0);
    CHECK_NEAR(m.rise_time_s, 1 + 0.4 / 0.7 - 0.2, 1e-12, 0);
    CHECK_NEAR(m.final_error_rad, 0.02, 1e-12, 0);
  }
  // The last sample outside the band is the last one: not settled (+inf), though the
  // response passed through the band before.
  {
    const std::vector<double> theta = {0, 0.6, 1.0, 1.0, 1.1};
    const StepMetrics m = step_metrics(times(5), theta, std::vector<double>(5, 0.0), 1.0);
    CHECK(std::isinf(m.settling_time_s));
    CHECK(!m.settled());
    CHECK_NEAR(m.final_error_rad, 0.1, 1e-12, 0);
  }
  // Never reaching 90 %: rise time +inf (10 % reached at 0.25 s).
  {
    const std::vector<double> theta = {0, 0.4, 0.8, 0.85, 0.85};
    const StepMetrics m = step_metrics(times(5), theta, std::vector<double>(5, 0.0), 1.0);
    CHECK(std::isinf(m.rise_time_s));
    CHECK(!m.settled());
  }
  // Already beyond 10 % at the first sample: the 10 % time is that sample's; never outside
  // the band: settling time 0.
  {
    const std::vector<double> theta = {0.5, 0.9, 1.0};
    StepMetricsAccumulator acc(0.5);
    for (std::size_t i = 0; i < theta.size(); ++i) acc.add(0.5 * i, theta[i] * 0.5, 0, 0);
    CHECK(acc.finish().rise_time_s == 0.5);  // 0.9·θref reached at the second sample
    const StepMetrics inside = step_metrics({0, 1}, {1.0, 1.01}, {0, 0}, 1.0);
    CHECK(inside.settling_time_s == 0.0);
    CHECK(inside.settled());
  }
  // The settling-bound excess, by hand: θref = 2 (band 0.04), errors 1, 0.1, −0.05, 0.03,
  // −0.01, 0 at t = 0..5: the largest |e| after T over the band, minus 1. The settling time
  // is 2 (e = −0.05 is the last outside): the excess is ≤ 0 exactly from T = 2 on, and
  // between samples it does not change with T (−1 after the last sample: only the last
  // sample, e = 0, counts).
  // Tolerance: θ = 2 − e and back cost up to two ulps of 2, 2.2e-14 once over the band.
  {
    constexpr double kUlps = 2.5e-14;
    const std::vector<double> error = {1, 0.1, -0.05, 0.03, -0.01, 0};
    const auto excess_after = [&](double bound_s) {
      StepMetricsAccumulator acc(2.0, 0.02, bound_s);
      for (std::size_t i = 0; i < error.size(); ++i)
        acc.add(static_cast<double>(i), 2.0 - error[i], 0);
      return acc.finish();
    };
    CHECK(excess_after(2.0).settling_time_s == 2.0);
    CHECK_NEAR(excess_after(0.0).settling_bound_excess, 0.1 / 0.04 - 1, 0, kUlps);
    CHECK_NEAR(excess_after(1.0).settling_bound_excess, 0.05 / 0.04 - 1, 0, kUlps);
    CHECK_NEAR(excess_after(1.5).settling_bound_excess, 0.05 / 0.04 - 1, 0, kUlps);
    CHECK_NEAR(excess_after(2.0).settling_bound_excess, 0.03 / 0.04 - 1, 0, kUlps);
    CHECK_NEAR(excess_after(3.0).settling_bound_excess, 0.01 / 0.04 - 1, 0, kUlps);
    CHECK(excess_after(5.0).settling_bound_excess == -1.0);
    CHECK(excess_after(9.0).settling_bound_excess == -1.0);
    // Not settled (the last sample, e = −0.05, outside): the last sample counts also for a
    // bound past it, so the excess is > 0 as Ts = +∞ > T.
    StepMetricsAccumulator unsettled(2.0, 0.02, 9.0);
    for (std::size_t i = 0; i < 3; ++i) unsettled.add(static_cast<double>(i), 2.0 - error[i], 0);
    CHECK(std::isinf(unsettled.finish().settling_time_s));
    CHECK_NEAR(unsettled.finish().settling_bound_excess, 0.05 / 0.04 - 1, 0, kUlps);
    // Without a bound it is not measured.
    CHECK(std::isnan(step_metrics(times(6), scaled(error, 1.0), error, 2.0).settling_bound_excess));
    // A sample exactly on the band's edge is inside (the settling time's rule): excess 0.
    StepMetricsAccumulator edge(1.0, 0.5, 0.0);
    edge.add(0.0, 1.0, 0);
    edge.add(1.0, 0.5, 0);
    CHECK(edge.finish().settling_bound_excess == 0.0);
    CHECK(edge.finish().settling_time_s == 0.0);
  }
  CHECK_THROWS_WITH(StepMetricsAccumulator(1.0, 0.02, -1.0), "settling_bound_s = -1");
  CHECK_THROWS_WITH(StepMetricsAccumulator(1.0, 0.02, INFINITY), "settling_bound_s = inf");
  // A zero step has no band (2 % of 0); misuse is refused, naming what is wrong.
  CHECK_THROWS_WITH(step_metrics({0, 1}, {0, 0}, {0, 0}, 0.0), "theta_ref_rad = 0");
  CHECK_THROWS_WITH(step_metrics({0, 1}, {0, 0}, {0}, 1.0), "equally long");
  CHECK_THROWS_WITH(step_metrics({0, 1}, {0, 0}, {0, 0}, 1.0, 1.5), "band_fraction = 1.5");
  CHECK_THROWS_WITH(step_metrics({1, 0}, {0, 0}, {0, 0}, 1.0), "increasing");
  return flextune_test::report();
}
