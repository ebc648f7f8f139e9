// The oracle's fast path: the arm under a built-in law (pd, mpid), integrated by a
// hand-written Dormand–Prince 8(5,3) (util/dop853.hpp) over fixed-size arrays, with the
// law's kinks handled exactly instead of smeared by the error control.
//
// Why a hand-written integrator (measured on the 2-core EPYC VM at load average ~6,
// bench_simulation, thread-CPU medians of 5; docs/performance.md): the default task,
// N = 2, criterion only, 0.27 ms and 8 454 evaluations here against ARKODE Cash–Karp at
// its defaults 3.2 ms and 30 178 (12×); N = 5 2.6 ms against 9.7 ms (3.7×). Per step
// ARKODE pays generic N_Vector calls, pow() in its controller and an unoptimised Debian
// build; this right-hand side is a few dozen flops. Accuracy: worst relative criterion
// error 8.5e-8 over 107 stable random tasks (seed 2, test_fast_oracle; ARKODE's default
// reached 1.1e-6 on such tasks).
//
// Tolerances (IntegratorSettings::kDop853*, chosen on seed 1 with
// benchmarks/oracle_accuracy, reported on seed 2): rtol 1e-5, absolute 1e-6 per radian of
// move; PI step control (β = 0.06) and a step cap of 0.25 rad of the slowest flexible mode.
// At N ≥ 4 the steps are set by the stability of the fastest mode (|λ|h at the boundary),
// not the tolerances: N = 5 costs 44 000 evaluations whatever the tolerance, and its
// error is ~1e-10.
//
// Kinks. |δ|δ̇ (mpid) has a jump in its second derivative at δ = 0 (~30 crossings a run);
// saturation |u| ≤ u_max a jump in the first derivative of u; ∫t|e| (a secondary
// quadrature) a kink in its integrand. Each is written with a sign held fixed over a step
// (σδ for |δ|, the saturation regime, σe for |e|), so every step integrates a smooth
// (polynomial) right-hand side at full order. When a step ends with a switching
// function's sign changed, the crossing is located on the step's 7th-order interpolant and
// the step is redone to end just past it; the sign is flipped there. A step also ends
// exactly at t_final. The divergence bounds are located the same way.
//
// Criterion. Ṗ = δ² − P, C = e^t·P(t) (d/dt(eᵗP) = eᵗδ²): no exp() in the right-hand side
// and P is of the order of δ² near the end. P and the other quadratures are left out of
// the error norm (they do not feed back; their accuracy follows the states').
#pragma once

#include <flextune/control/law.hpp>
#include <flextune/plant/arm.hpp>

#include <cstddef>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace flextune::sim {

struct SimulationOptions;
struct SimulationResult;

namespace fast {

/// The gains of a law the fast path integrates exactly as the law computes it (PdLaw,
/// MpidLaw); empty for any other law (mpid-relay, a user's own), which SUNDIALS runs.
std::optional<control::Gains> supported_gains(const control::ControlLaw& law);

/// What a step's response can reach, bounded from its end values and slopes.
struct StepBounds {
  double theta_lo_rad = 0, theta_hi_rad = 0;
  double abs_u_hi_V = 0;  ///< after saturation
  double abs_delta_hi_m = 0;
};

/// One accepted step of a logged run (Observation::logged_steps): [t0, t_end] with t_end
/// computed as t0 + h (the time a grid point at the step's end is reported at), its
/// bounds, and for the step in which the run diverged the time it stopped (t_stop < t_end;
/// +∞ for every other step).
struct LoggedStep {
  double t0_s = 0, t_end_s = 0;
  double t_stop_s = std::numeric_limits<double>::infinity();
  StepBounds bounds;
};

/// A logged run's states, valid during the logged_steps callback only: the step's end
/// state (the integrator's, not its interpolant's) and its 7th-order interpolant at t in
/// (t0, t_end), recomputed from the step's start with the signs it was taken with (the
/// same arithmetic, so the same bits as if built then; 16 evaluations, the last step
/// asked for kept).
struct StepStates {
  std::function<const double*(std::size_t step)> end_state;
  std::function<const double*(std::size_t step, double t_s)> interpolant;
};

/// Where a run is observed between steps: next_time() is the next time wanted (+∞ when
/// none), observe() receives the state [θ, q.., θ̇, q̇..] there (interpolated, 7th order,
/// which costs 3 evaluations in each step observed). Or, with logged_steps set (then
/// next_time and observe are not called), the run builds no interpolant: it logs each
/// step (start state, signs, bounds) and offers the log once it has ended, with the means
/// to recompute any step's states; the §9 metrics need only a few steps' grid points
/// (sim/grid_metrics.hpp).
struct Observation {
  std::function<double()> next_time;
  std::function<void(double t_s, const double* state)> observe;
  std::function<void(const std::vector<LoggedStep>&, const StepStates&)> logged_steps;
};

struct Outcome {
  bool stable = true;
  /// Empty when completed; else what stopped the run ("|theta - theta_ref| exceeded its
  /// bound", "solver failure (...)", ...), to be worded by the caller.
  std::string stop_reason;
  bool solver_failure = false;
  /// The wall-clock limit passed (stop_reason says where): a failure, not unstable.
  bool time_limit = false;
  double t_end_s = 0;
  std::vector<double> state;  ///< [θ, q.., θ̇, q̇..] at t_end
  /// ∫δ²eᵗ, then (secondary criteria only) ∫δ², ∫tδ², ∫e², ∫t|e|; over [0, t_end].
  std::vector<double> integrals;
  long rhs_evaluations = 0;
  long steps = 0;           ///< accepted steps (redone ones counted once)
  long rejected_steps = 0;  ///< by the error control
  long kink_crossings = 0;  ///< steps redone to end at a switching function's zero
};

/// Runs the step task from `initial_state` (2·dof values) with options' tolerances
/// (relative_tolerance; absolute_tolerance per radian of move, as the SUNDIALS path).
/// `observation` may be null. Options must have been validated.
Outcome run(const plant::ArmModel& model, const control::Gains& gains,
            const SimulationOptions& options, const std::vector<double>& initial_state,
            const Observation* observation);

/// What simulate() returns for a run without observation (criterion only) from its
/// outcome: stable, settled, reason, t_end_s, the criterion, final_error_rad, counts
/// (wall_time_s 0). simulate() and the batch oracle both report through it.
SimulationResult criterion_result(Outcome out, const SimulationOptions& options);

}  // namespace fast
}  // namespace flextune::sim
