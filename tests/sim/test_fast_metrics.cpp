// DESIGN §9 metrics on the fast path (dop853, observed from its 7th-order interpolant):
//  - metrics alone log the steps and look only at the grid points that can decide a
//    metric (sim/grid_metrics.hpp); the values must be exactly those of observing every
//    grid point (a stored trajectory observes all of them): on random tasks with random
//    modes, signs of θref, saturation, quadratures, horizons and grids, and on runs that
//    overshoot, saturate, never settle, settle at once, diverge or run out of steps;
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
#include <random>
#include <string>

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

bool same(double a, double b) {
  return a == b || (std::isnan(a) && std::isnan(b));
}

// The metrics of `o` (metrics alone: logged) equal those of every grid point observed.
// Returns the run with the metrics alone.
sim::SimulationResult same_as_every_point(const plant::ArmModel& m, const control::ControlLaw& law,
                                          const sim::SimulationOptions& o,
                                          const std::string& what) {
  const sim::SimulationResult logged = sim::simulate(m, law, o);
  sim::SimulationOptions every = o;
  every.sample_interval_s = o.metrics_interval_s;
  const sim::SimulationResult all = sim::simulate(m, law, every);
  const sim::Criteria &a = logged.criteria, &b = all.criteria;
  const bool ok = logged.stable == all.stable && logged.settled == all.settled &&
                  logged.t_end_s == all.t_end_s && same(a.settling_time_s, b.settling_time_s) &&
                  same(a.overshoot_percent, b.overshoot_percent) &&
                  same(a.rise_time_s, b.rise_time_s) && same(a.peak_theta_rad, b.peak_theta_rad) &&
                  same(a.peak_abs_command_V, b.peak_abs_command_V) &&
                  same(a.peak_tip_deflection_m, b.peak_tip_deflection_m) &&
                  same(a.final_error_rad, b.final_error_rad) && same(a.criterion, b.criterion) &&
                  same(a.settling_bound_excess, b.settling_bound_excess);
  CHECK(ok);
  // With a bound: measured exactly when asked for, and ≤ 0 exactly when the settling time
  // meets it (also for a bound past the last grid point).
  CHECK(std::isnan(a.settling_bound_excess) == std::isnan(o.settling_bound_s));
  if (logged.stable && !std::isnan(o.settling_bound_s)) {
    CHECK((a.settling_bound_excess <= 0) == (a.settling_time_s <= o.settling_bound_s));
  }
  if (!ok) {
    std::fprintf(stderr,
                 "%s: logged / every point: stable %d/%d, settling %.17g/%.17g, overshoot "
                 "%.17g/%.17g, rise %.17g/%.17g, peak |u| %.17g/%.17g, peak |delta| "
                 "%.17g/%.17g, settling-bound excess %.17g/%.17g\n",
                 what.c_str(), logged.stable, all.stable, a.settling_time_s, b.settling_time_s,
                 a.overshoot_percent, b.overshoot_percent, a.rise_time_s, b.rise_time_s,
                 a.peak_abs_command_V, b.peak_abs_command_V, a.peak_tip_deflection_m,
                 b.peak_tip_deflection_m, a.settling_bound_excess, b.settling_bound_excess);
  }
  return logged;
}

sim::SimulationOptions metrics_only(double theta_ref_deg, double u_max_V = INFINITY) {
  sim::SimulationOptions o;
  o.theta_ref_rad = theta_ref_deg * kDeg;
  o.secondary_criteria = false;
  o.time_domain_metrics = true;
  o.max_abs_command_V = u_max_V;
  return o;
}

plant::ArmModel arm(double payload_kg, int modes = 2) {
  plant::ArmParams p;
  p.payload_mass_kg = payload_kg;
  p.modes = modes;
  return plant::build_arm(p);
}

void compare(const flextune_test::OracleTask& task, double u_max_V, Worst& worst) {
  const plant::ArmModel m = arm(task.payload_kg);
  const control::MpidLaw law({task.kp, task.kd, task.kvc});
  const sim::SimulationOptions o = metrics_only(task.theta_ref_deg, u_max_V);
  const sim::SimulationResult skipped = same_as_every_point(m, law, o, "ARKODE task");
  if (!skipped.stable) return;
  const sim::Criteria& a = skipped.criteria;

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

// Random tasks on the default domain with what else a run can vary, drawn from `seed`.
void random_variants(unsigned seed, int count) {
  std::printf("random variants: seed %u, %d tasks\n", seed, count);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const auto tasks = flextune_test::random_tasks(seed, count);
  for (int i = 0; i < count; ++i) {
    const auto& task = tasks[static_cast<std::size_t>(i)];
    const int modes = 1 + static_cast<int>(u(rng) * 5);
    const double sign = u(rng) < 0.3 ? -1.0 : 1.0;
    const double u_max = u(rng) < 0.3 ? 5 + 100 * u(rng) : INFINITY;
    sim::SimulationOptions o = metrics_only(sign * task.theta_ref_deg, u_max);
    o.secondary_criteria = u(rng) < 0.3;
    const double r = u(rng);
    o.t_final_s = r < 0.6 ? 10.0 : r < 0.8 ? 0.5 + 5 * u(rng) : 2.0005;
    if (u(rng) < 0.2) o.metrics_interval_s = 2.5e-3;
    // A settling bound on most: anywhere in the run, on a grid time, or past its end.
    const double b = u(rng);
    if (b < 0.6) {
      o.settling_bound_s = o.t_final_s * u(rng);
    } else if (b < 0.75) {
      o.settling_bound_s =
          o.metrics_interval_s * std::floor(o.t_final_s / o.metrics_interval_s * u(rng));
    } else if (b < 0.8) {
      o.settling_bound_s = o.t_final_s * (1 + u(rng));
    }
    const std::string what = "seed " + std::to_string(seed) + " variant " + std::to_string(i) +
                             " (N = " + std::to_string(modes) + ", theta_ref " +
                             std::to_string(sign * task.theta_ref_deg) + ", u_max " +
                             std::to_string(u_max) + ", t_final " + std::to_string(o.t_final_s) +
                             ")";
    same_as_every_point(arm(task.payload_kg, modes), control::MpidLaw({task.kp, task.kd, task.kvc}),
                        o, what);
  }
}

void special_runs() {
  const plant::ArmModel m = arm(0.5);
  const control::MpidLaw law({600, 400, 2e5});
  {
    // The cost: the logged run recomputes only the few steps whose grid points decide a
    // metric, 16 evaluations each (here 15 of 589 steps: 238 evaluations on the
    // criterion-only run's 8 478); the same steps as the criterion-only run.
    const sim::SimulationResult logged = same_as_every_point(m, law, metrics_only(24), "default");
    sim::SimulationOptions criterion_only = metrics_only(24);
    criterion_only.time_domain_metrics = false;
    const sim::SimulationResult c = sim::simulate(m, law, criterion_only);
    std::printf("default task: %ld evaluations with the metrics, %ld without\n",
                logged.rhs_evaluations, c.rhs_evaluations);
    CHECK(logged.steps == c.steps);
    CHECK(logged.rhs_evaluations <= c.rhs_evaluations + 16 * 30);
    // A settling bound just before, at and after the settling time (a grid time), and
    // before the rise: the few steps after the bound whose bounds could hold the largest
    // |e| are recomputed (the same 15 steps, or a handful more).
    const double ts = logged.criteria.settling_time_s;
    for (double bound : {ts - 1e-3, ts, ts + 1e-3, 0.05}) {
      sim::SimulationOptions o = metrics_only(24);
      o.settling_bound_s = bound;
      const sim::SimulationResult r =
          same_as_every_point(m, law, o, "default, settling bound " + std::to_string(bound));
      std::printf("default task, settling bound %.4f s: excess %.6g, %ld evaluations\n", bound,
                  r.criteria.settling_bound_excess, r.rhs_evaluations);
      CHECK(r.rhs_evaluations <= c.rhs_evaluations + 16 * 40);
    }
  }
  // Saturated at the start (600·0.42 V ≫ 10 V) and through the regime boundaries; the
  // peak |u| is u_max from t = 0 on.
  same_as_every_point(m, law, metrics_only(24, 10.0), "saturated at 10 V");
  same_as_every_point(m, control::MpidLaw({700, 150, 5e5}), metrics_only(24, 60.0),
                      "saturated at 60 V");
  same_as_every_point(m, *control::make_law("pd", {600, 400, 0}), metrics_only(24), "pd");
  // Diverges at 9.7 s: the metrics over [0, t_end], the last step's points before the bound.
  const sim::SimulationResult diverged = same_as_every_point(m, control::MpidLaw({600, 400, 5e7}),
                                                             metrics_only(24), "diverging Kvc 5e7");
  CHECK(!diverged.stable && diverged.reason.find("exceeded its bound") != std::string::npos);
  // Out of steps: the metrics of the steps taken.
  sim::SimulationOptions budget = metrics_only(24);
  budget.integrator.max_steps = 50;
  const sim::SimulationResult out = same_as_every_point(m, law, budget, "out of steps");
  CHECK(!out.stable && out.reason.find("max_steps") != std::string::npos);
  // Never settles (oscillates about 45 deg off).
  const sim::SimulationResult never =
      same_as_every_point(m, control::MpidLaw({600, 400, 3e6}), metrics_only(24), "never settles");
  CHECK(never.stable && !never.settled && std::isinf(never.criteria.settling_time_s));
  // Starts at rest at θref (settled from t = 0: settling 0, rise 0) and near it, in the band.
  sim::SimulationOptions at_ref = metrics_only(24);
  at_ref.initial_positions = {24 * kDeg, 0, 0};
  const sim::SimulationResult at = same_as_every_point(m, law, at_ref, "starts at theta_ref");
  CHECK(at.criteria.settling_time_s == 0 && at.criteria.rise_time_s == 0);
  at_ref.initial_positions = {0.99 * 24 * kDeg, 0.001, 0};
  same_as_every_point(m, law, at_ref, "starts in the band");
  // Off rest; a horizon that is not a multiple of the grid; the quadratures on.
  sim::SimulationOptions off_rest = metrics_only(24);
  off_rest.initial_positions = {0.1, 0.002, -0.001};
  off_rest.initial_rates = {0.0, 0.05, 0.0};
  same_as_every_point(m, law, off_rest, "off rest");
  sim::SimulationOptions odd = metrics_only(24);
  odd.t_final_s = 3.7004;
  odd.secondary_criteria = true;
  same_as_every_point(m, law, odd, "t_final 3.7004 s, all criteria");
  // Settles early (0.62 s: stiff, well damped, a light payload; the band is then 9.4 s
  // of steps inside it) and a short run that ends before the rise is complete.
  const sim::SimulationResult early = same_as_every_point(
      arm(0.25), control::MpidLaw({5000, 800, 0}), metrics_only(24), "settles early");
  CHECK(early.settled && early.criteria.settling_time_s < 0.7);
  sim::SimulationOptions brief = metrics_only(24);
  brief.t_final_s = 0.3;
  same_as_every_point(m, law, brief, "0.3 s horizon");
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
  special_runs();
  random_variants(6, 60);
  // Variant 90 (N = 5): a 9.7 ms step (ω_max·h = 16) whose interpolant swings to |u| =
  // 257 V between ends at 6–9 V; the end-value bounds missed it (fast_runner.hpp, the
  // interpolant's own bounds above kStiffTurn_rad).
  random_variants(107, 100);
  return flextune_test::report();
}
