// DESIGN §9 metrics on the fast path (dop853, observed from its 7th-order interpolant):
//  - metrics alone skip the steps whose bounds show they cannot change a metric; the
//    values must be exactly those of observing every grid point (a stored trajectory
//    observes all of them), on random tasks and on saturating and overshooting ones;
//  - against the SUNDIALS path on its 1 ms grid (ARKODE, its defaults: the
//    implementation before dop853), within what the grid and that path's accuracy imply
//    (see the tolerances below).
#include <flextune/control/law.hpp>
#include <flextune/plant/arm.hpp>
#include <flextune/sim/simulator.hpp>

#include "check.hpp"
#include "sim/oracle_reference.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

using namespace flextune;
constexpr double kDeg = 3.14159265358979323846 / 180.0;

namespace {

// Measured over these 19 tasks (seed 4 and three chosen ones): rise 3.8e-8 s, overshoot
// 9.5e-6 percentage points, peak |u| 5.4e-6 relative, peak |δ| 4.0e-6 relative, settling
// time equal; each tolerance is 2.5–5× its measurement.
constexpr double kRiseTol_s = 1e-7, kOvershootTol_pct = 3e-5, kPeakUTol = 2e-5,
                 kPeakDeltaTol = 2e-5;

struct Worst {
  double settling_s = 0, rise_s = 0, overshoot_pct = 0, peak_u_rel = 0, peak_delta_rel = 0;
};

void compare(const flextune_test::OracleTask& task, double u_max_V, Worst& worst) {
  plant::ArmParams p;
  p.payload_mass_kg = task.payload_kg;
  const plant::ArmModel m = plant::build_arm(p);
  const control::MpidLaw law({task.kp, task.kd, task.kvc});
  sim::SimulationOptions o;
  o.theta_ref_rad = task.theta_ref_deg * kDeg;
  o.secondary_criteria = false;
  o.time_domain_metrics = true;
  o.max_abs_command_V = u_max_V;
  const sim::SimulationResult skipped = sim::simulate(m, law, o);
  sim::SimulationOptions every = o;
  every.sample_interval_s = 1e-3;
  const sim::SimulationResult all = sim::simulate(m, law, every);
  if (!skipped.stable) {
    CHECK(!all.stable);
    return;
  }
  const sim::Criteria &a = skipped.criteria, &b = all.criteria;
  CHECK(a.settling_time_s == b.settling_time_s);
  CHECK(a.overshoot_percent == b.overshoot_percent);
  CHECK(a.rise_time_s == b.rise_time_s);
  CHECK(a.peak_theta_rad == b.peak_theta_rad);
  CHECK(a.peak_abs_command_V == b.peak_abs_command_V);
  CHECK(a.peak_tip_deflection_m == b.peak_tip_deflection_m);
  CHECK(a.final_error_rad == b.final_error_rad);
  CHECK(skipped.settled == all.settled);

  sim::SimulationOptions old = o;
  old.integrator = sim::IntegratorSettings::defaults_for(ode::Method::arkode_erk);
  const sim::SimulationResult s = sim::simulate(m, law, old);
  CHECK(s.stable);
  const sim::Criteria& c = s.criteria;
  CHECK(skipped.settled == s.settled);
  if (std::isfinite(a.settling_time_s) && std::isfinite(c.settling_time_s)) {
    worst.settling_s = std::max(worst.settling_s, std::fabs(a.settling_time_s - c.settling_time_s));
    // Settling time is a grid time: a state difference can move a sample at the band's
    // edge across it, by one grid interval at most for these accuracies.
    CHECK_NEAR(a.settling_time_s, c.settling_time_s, 0, 1e-3 + 1e-9);
  }
  worst.rise_s = std::max(worst.rise_s, std::fabs(a.rise_time_s - c.rise_time_s));
  worst.overshoot_pct =
      std::max(worst.overshoot_pct, std::fabs(a.overshoot_percent - c.overshoot_percent));
  worst.peak_u_rel =
      std::max(worst.peak_u_rel, std::fabs(a.peak_abs_command_V / c.peak_abs_command_V - 1));
  worst.peak_delta_rel = std::max(worst.peak_delta_rel,
                                  std::fabs(a.peak_tip_deflection_m / c.peak_tip_deflection_m - 1));
  // Same grid, same linear interpolation: the rise time differs by the states' error only.
  CHECK_NEAR(a.rise_time_s, c.rise_time_s, 0, kRiseTol_s);
  CHECK_NEAR(a.overshoot_percent, c.overshoot_percent, 0, kOvershootTol_pct);
  CHECK_NEAR(a.peak_abs_command_V, c.peak_abs_command_V, kPeakUTol, 0);
  // ARKODE's grid values come from its cubic Hermite interpolant (ode.cpp), O(h⁴): on
  // the 145 rad/s deflection with ~2 ms steps that is ~1e-5 relative.
  CHECK_NEAR(a.peak_tip_deflection_m, c.peak_tip_deflection_m, kPeakDeltaTol, 0);
}

}  // namespace

int main() {
  Worst worst;
  for (const auto& task : flextune_test::random_tasks(4, 16)) compare(task, INFINITY, worst);
  compare({24, 0.5, 600, 400, 8e5}, INFINITY, worst);  // overshoots to ~24.7°
  compare({24, 0.5, 600, 400, 2e5}, 10.0, worst);      // saturated at the start
  compare({24, 0.5, 600, 400, 3e6}, INFINITY, worst);  // stable, not settled
  std::printf(
      "against ARKODE's 1 ms grid: settling %.3g s, rise %.3g s, overshoot %.3g %%, "
      "peak |u| %.3g rel, peak |delta| %.3g rel\n",
      worst.settling_s, worst.rise_s, worst.overshoot_pct, worst.peak_u_rel, worst.peak_delta_rel);
  return flextune_test::report();
}
