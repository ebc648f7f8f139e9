// The oracle: closed-loop simulation of the flexible arm on the step task (DESIGN §3–§4).
// Re-entrant: every call owns its SUNDIALS context and memory, so simulations run in
// parallel threads on a shared (const) ArmModel and ControlLaw.
#pragma once

#include <flextune/control/law.hpp>
#include <flextune/plant/arm.hpp>
#include <flextune/util/ode.hpp>
#include <flextune/util/units.hpp>

#include <limits>
#include <string>
#include <vector>

namespace flextune::sim {

/// Integrator settings. The defaults were chosen by measurement (simulator.cpp,
/// fast_oracle.hpp): dop853, the fast path, for the built-in laws pd and mpid; a law it
/// does not take (mpid-relay, a user's own) runs on SUNDIALS with sundials_equivalent().
/// Both give the criterion to better than 1e-6 relative against a tight reference.
struct IntegratorSettings {
  ode::Method method = ode::Method::dop853;
  /// ARKODE ERK table by its SUNDIALS name (arkode-erk only).
  std::string erk_table = "ARKODE_CASH_KARP_6_4_5";
  double relative_tolerance = kDop853RelativeTolerance;
  /// Absolute tolerance on the states (rad, m, rad/s, m/s) per radian of |θref| (at least
  /// 0.01 rad); for SUNDIALS the integrals get it times |θref|·1e-3 (dop853 leaves them
  /// out of the error norm). Small, because late deflections, weighted by eᵗ, decide the
  /// criterion.
  double absolute_tolerance = kDop853AbsoluteTolerance;
  long max_steps = 1000000;

  static constexpr double kDop853RelativeTolerance = 1e-5;
  static constexpr double kDop853AbsoluteTolerance = 1e-6;
  /// ARKODE Cash–Karp's (the default before dop853; simulator.cpp says why).
  static constexpr double kSundialsRelativeTolerance = 1e-8;
  static constexpr double kSundialsAbsoluteTolerance = 1e-10;

  /// The defaults for `method`: dop853's tolerances above, or for a SUNDIALS method the
  /// SUNDIALS ones (Cash–Karp table for arkode-erk).
  static IntegratorSettings defaults_for(ode::Method method);
  /// What a dop853 setting runs on SUNDIALS (a law the fast path does not take):
  /// arkode-erk, Cash–Karp, with the SUNDIALS tolerances scaled by the factor by which
  /// these differ from dop853's defaults. Other methods: unchanged.
  IntegratorSettings sundials_equivalent() const;
  /// The same settings with both tolerances divided by `factor` (accuracy studies).
  IntegratorSettings tightened(double factor) const;
};

struct SimulationOptions {
  double theta_ref_rad = util::deg_to_rad(24.0);  // as an option or file of 24 deg reads
  double t_final_s = 10.0;
  /// Divergence bounds (DESIGN §3): |θ − θref| > π rad, or |δ| > L/2.
  double max_abs_error_rad = 3.14159265358979323846;
  double max_abs_deflection_fraction_of_length = 0.5;
  /// Actuator saturation |u| ≤ u_max (V); infinity means none.
  double max_abs_command_V = std::numeric_limits<double>::infinity();
  /// > 0: record the trajectory every this many seconds (t = 0 and t_final included).
  double sample_interval_s = 0.0;
  /// Also integrate ∫δ², ∫tδ², ∫e², ∫t|e| (else they are reported as NaN). Off makes the
  /// run about a third faster; the oracle turns it off.
  bool secondary_criteria = true;
  /// The DESIGN §9 metrics (settling time, overshoot, rise time, peak |u|, peak |δ|) need
  /// the response between steps: when true, the run is observed on the grid
  /// t_k = k·metrics_interval_s, t_final included (also when no trajectory is stored).
  /// Needs θref ≠ 0. `settled` does not need it (see SimulationResult::settled).
  bool time_domain_metrics = false;
  double metrics_interval_s = 1e-3;  ///< §9's grid; also the shortest horizon accepted
  /// Settling band, as a fraction of |θref|.
  double settling_band_fraction = 0.02;
  /// A settling-time bound (s) a requirement sets: with time_domain_metrics the run also
  /// reports Criteria::settling_bound_excess for it. NaN (the default): none; else finite
  /// and ≥ 0. Part of the archive key (the excess depends on it).
  double settling_bound_s = std::numeric_limits<double>::quiet_NaN();
  /// Initial generalised coordinates and rates (empty: all zero, the step task).
  std::vector<double> initial_positions;
  std::vector<double> initial_rates;
  IntegratorSettings integrator;
  /// Wall-clock limit of the run (s), > 0; infinity (the default): none. A run still going
  /// when it passes ends as a failure (SimulationResult::failed, its reason naming the limit
  /// and the simulated time reached), checked every sim::Deadline::kCheckEvery steps (or
  /// right-hand sides on SUNDIALS). Off by default because a result must not depend on the
  /// machine's speed and load, and a dop853 run is bounded anyway by max_steps (1e6 steps,
  /// about a second); it bounds a SUNDIALS run (a user's law) or an oracle of one's own.
  double wall_time_limit_s = std::numeric_limits<double>::infinity();

  /// Throws std::invalid_argument naming the offending option.
  void validate(const plant::ArmModel& model) const;
};

struct Trajectory {
  std::vector<double> t_s, theta_rad, theta_dot_rad_s, delta_m, delta_dot_m_s, u_V, y_tip_m;
  /// Full generalised coordinates and rates per sample (for energy checks).
  std::vector<std::vector<double>> positions, rates;
  std::size_t size() const { return t_s.size(); }
};

/// DESIGN §3 criteria, all from one run. Integrals cover [0, t_end] with t_end the time
/// the run ended (t_final unless it diverged; then `criterion` is +∞).
struct Criteria {
  double criterion = 0;  ///< ∫δ²eᵗ dt, m² s (the objective)
  double integral_delta_sq = std::numeric_limits<double>::quiet_NaN();    ///< ∫δ² dt
  double integral_t_delta_sq = std::numeric_limits<double>::quiet_NaN();  ///< ∫tδ² dt
  double ise_error = std::numeric_limits<double>::quiet_NaN();            ///< ∫e² dt
  double itae_error = std::numeric_limits<double>::quiet_NaN();           ///< ∫t|e| dt
  /// DESIGN §9, from the response observed on the metrics grid (time_domain_metrics; see
  /// criterion::StepMetrics for the definitions); NaN when not observed. A run that
  /// diverged has them over [0, t_end]. Settling time is +∞ when not settled, rise time +∞
  /// when 90 % of θref is never reached.
  double settling_time_s = std::numeric_limits<double>::quiet_NaN();
  double overshoot_percent = std::numeric_limits<double>::quiet_NaN();
  double rise_time_s = std::numeric_limits<double>::quiet_NaN();
  double peak_theta_rad = std::numeric_limits<double>::quiet_NaN();
  double peak_abs_command_V = std::numeric_limits<double>::quiet_NaN();  ///< after saturation
  /// |e(t_end)|, from the final state: set with or without time_domain_metrics.
  double final_error_rad = std::numeric_limits<double>::quiet_NaN();
  double peak_tip_deflection_m = std::numeric_limits<double>::quiet_NaN();
  /// With SimulationOptions::settling_bound_s T: max over the grid points after T and the
  /// last one of |θ − θref|/(band·|θref|), minus 1 — ≤ 0 exactly when the settling time is
  /// ≤ T, and continuous in the gains where the settling time jumps (criterion::StepMetrics).
  /// NaN without a bound or the metrics.
  double settling_bound_excess = std::numeric_limits<double>::quiet_NaN();
};

struct SimulationResult {
  bool stable = false;
  /// DESIGN §9: stable, and the settling time on the metrics grid is finite — which holds
  /// exactly when the grid's last sample, at t_final, is inside the band
  /// |θ − θref| ≤ band·|θref|. So it is decided from the final state, at no cost, with or
  /// without time_domain_metrics. False when θref = 0 (no step, no band).
  bool settled = false;
  /// The evaluation failed (its wall-clock limit passed): no verdict on the closed loop.
  /// stable and settled are then false and the criteria NaN; never train on such a run.
  bool failed = false;
  std::string reason;  ///< "completed", or why the run diverged or failed
  double t_end_s = 0;
  Criteria criteria;
  long rhs_evaluations = 0;
  long steps = 0;
  double wall_time_s = 0;
  Trajectory trajectory;  ///< empty unless sample_interval_s > 0
};

/// Runs one closed-loop simulation. Misuse (invalid options) throws
/// std::invalid_argument; divergence and solver failure are results (stable = false).
SimulationResult simulate(const plant::ArmModel& model, const control::ControlLaw& law,
                          const SimulationOptions& options);

}  // namespace flextune::sim
