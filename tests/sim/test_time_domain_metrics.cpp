// The simulator's DESIGN §9 metrics come from the 1 ms grid, whatever the trajectory's
// sampling, and `settled` (decided from the final state alone) agrees with the grid's
// settling time.
#include <flextune/control/law.hpp>
#include <flextune/criterion/step_metrics.hpp>
#include <flextune/plant/arm.hpp>
#include <flextune/sim/simulator.hpp>

#include "check.hpp"

#include <cmath>
#include <cstdio>

using namespace flextune;

int main() {
  const plant::ArmModel m = plant::build_arm({});
  for (double kvc : {0.0, 8e5, 3e6}) {
    const control::MpidLaw law({600, 400, kvc});
    sim::SimulationOptions o;
    o.time_domain_metrics = true;
    // Stored every 0.25 ms: the metrics must still be those of the 1 ms grid.
    o.sample_interval_s = 2.5e-4;
    const sim::SimulationResult r = sim::simulate(m, law, o);
    std::vector<double> t, theta, u, delta;
    for (std::size_t i = 0; i < r.trajectory.size(); i += 4) {  // every 4th: the 1 ms grid
      t.push_back(r.trajectory.t_s[i]);
      theta.push_back(r.trajectory.theta_rad[i]);
      u.push_back(r.trajectory.u_V[i]);
      delta.push_back(r.trajectory.delta_m[i]);
    }
    CHECK(t.size() == 10001);
    const criterion::StepMetrics g = criterion::step_metrics(t, theta, u, delta, o.theta_ref_rad);
    const sim::Criteria& c = r.criteria;
    std::printf("Kvc %g: settling %g s, overshoot %g %%, rise %g s, settled %d\n", kvc,
                c.settling_time_s, c.overshoot_percent, c.rise_time_s, r.settled);
    CHECK(c.settling_time_s == g.settling_time_s);
    CHECK(c.overshoot_percent == g.overshoot_percent);
    CHECK(c.rise_time_s == g.rise_time_s);
    CHECK(c.peak_abs_command_V == g.peak_abs_command_V);
    CHECK(c.peak_tip_deflection_m == g.peak_tip_deflection_m);
    CHECK(c.final_error_rad == g.final_error_rad);
    CHECK(r.settled == g.settled());
    // On the 1 ms grid a finite settling time is a whole number of milliseconds.
    if (std::isfinite(c.settling_time_s)) {
      CHECK_NEAR(c.settling_time_s * 1e3, std::round(c.settling_time_s * 1e3), 0, 1e-9);
    }
    // `settled` without observing the grid (the oracle's way) is the same.
    sim::SimulationOptions bare;
    bare.secondary_criteria = false;
    CHECK(sim::simulate(m, law, bare).settled == r.settled);
  }
  // Kvc = 3e6 is stable but ends 45 deg from the target (DESIGN §9: not settled).
  sim::SimulationOptions o;
  const sim::SimulationResult wild = sim::simulate(m, control::MpidLaw({600, 400, 3e6}), o);
  CHECK(wild.stable);
  CHECK(!wild.settled);
  // A diverged run is not settled; θref = 0 has no band: refused with the metrics.
  CHECK(!sim::simulate(m, control::MpidLaw({600, 400, 1e7}), o).settled);
  o.time_domain_metrics = true;
  o.theta_ref_rad = 0;
  CHECK_THROWS_WITH(sim::simulate(m, control::PdLaw(600, 400), o), "theta_ref_rad = 0");
  o.theta_ref_rad = 0.1;
  o.t_final_s = 5e-4;
  CHECK_THROWS_WITH(sim::simulate(m, control::PdLaw(600, 400), o), "metrics_interval_s = 0.001");
  return flextune_test::report();
}
