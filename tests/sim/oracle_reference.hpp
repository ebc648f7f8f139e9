// The reference the fast oracle is measured against, independent of its code: SUNDIALS
// CVODE Adams on the generic right-hand side (ArmDynamics, |δ| as written) at rtol 1e-13,
// with δ = 0 declared a switching function and CVODE restarted at every root (CVodeReInit
// from the root, where its Nordsieck history gives the state at full order) — no step
// spans the kink, and none of the fast path's sign-holding code is used; a stop time at
// t_final, so the criterion is not interpolated back.
// Measured (default task, Kvc 2e5 and 8e5): rtol 1e-12 → 1e-13 moves it by 3e-10 and
// 5e-11; at 1e-13 it agrees with dop853 at 1e-13 to 2e-11 (ARKODE with ERKStepReset at the
// roots converged far more slowly: ±1e-7 at 1e-12, from its Hermite interpolant).
// Also the random tasks of the arm's default domain (data/domain.hpp), drawn from a seed.
#pragma once

#include <flextune/control/law.hpp>
#include <flextune/plant/arm.hpp>
#include <flextune/sim/arm_dynamics.hpp>
#include <flextune/util/ode.hpp>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace flextune_test {

struct OracleTask {
  double theta_ref_deg, payload_kg, kp, kd, kvc;
};

/// Uniform on the default domain: θref [5, 25] deg, Mt [0.25, 0.5] kg, Kp [300, 800],
/// Kd [100, 400], Kvc [0, 1e6].
inline std::vector<OracleTask> random_tasks(unsigned seed, int count) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<OracleTask> tasks;
  for (int i = 0; i < count; ++i) {
    OracleTask t;
    t.theta_ref_deg = 5 + 20 * u(rng);
    t.payload_kg = 0.25 + 0.25 * u(rng);
    t.kp = 300 + 500 * u(rng);
    t.kd = 100 + 300 * u(rng);
    t.kvc = 1e6 * u(rng);
    tasks.push_back(t);
  }
  return tasks;
}

/// mpid with δ = 0 declared as a switching function (the simulator's law interface).
class MpidWithKinkRoot final : public flextune::control::ControlLaw {
 public:
  explicit MpidWithKinkRoot(const flextune::control::Gains& g) : law_(g) {}
  double command(const flextune::control::Signals& s) const override { return law_.command(s); }
  std::string name() const override { return "mpid+root"; }
  int switching_function_count() const override { return 1; }
  void switching_functions(const flextune::control::Signals& s, double* g) const override {
    g[0] = s.delta_m;
  }

 private:
  flextune::control::MpidLaw law_;
};

struct ReferenceRun {
  bool stable = true;
  double criterion = std::numeric_limits<double>::infinity();
  long roots = 0;
};

/// The criterion over [0, t_final] at rtol `rtol` (absolute tolerance rtol·1e-2 per
/// radian of move on the states, as the simulator scales it), reset at each δ root.
inline ReferenceRun reference_criterion(const flextune::plant::ArmModel& model,
                                        const flextune::control::Gains& gains, double theta_ref_rad,
                                        double rtol = 1e-13, double t_final_s = 10.0) {
  using namespace flextune;
  const MpidWithKinkRoot law(gains);
  const sim::ArmDynamics::Limits limits{3.14159265358979323846, 0.5 * model.params.link_length_m,
                                        std::numeric_limits<double>::infinity()};
  sim::ArmDynamics dynamics(model, law, theta_ref_rad, limits, false);
  const int n = model.dof();
  const double move = std::max(std::fabs(theta_ref_rad), 1e-2);
  ode::Options o;
  o.method = ode::Method::cvode_adams;
  o.relative_tolerance = rtol;
  o.absolute_tolerance.assign(dynamics.size(), rtol * 1e-2 * move);
  o.absolute_tolerance[2 * n] = rtol * 1e-2 * move * move * 1e-3;
  o.max_steps = 10000000;
  o.stop_time_s = t_final_s;
  ode::Integrator integrator(dynamics, 0.0, std::vector<double>(dynamics.size(), 0.0), o);
  ReferenceRun run;
  double t = 0, last_root_t = -1;
  while (t < t_final_s) {
    const ode::StepResult r = integrator.advance(t_final_s);
    t = r.t;
    if (r.outcome == ode::Outcome::failure) {
      run.stable = false;
      return run;
    }
    if (r.outcome == ode::Outcome::root) {
      if (r.roots_found[0] != 0 || r.roots_found[1] != 0) {
        run.stable = false;
        return run;
      }
      if (t > last_root_t) {
        integrator.restart_after_discontinuity();
        last_root_t = t;
        ++run.roots;
      }
    }
  }
  run.criterion = integrator.state()[2 * n];
  return run;
}

}  // namespace flextune_test
