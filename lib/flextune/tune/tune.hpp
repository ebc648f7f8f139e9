// tune(): the vibration gain (or several gains) that minimises the criterion for a task,
// verified on the simulator, with the cost of getting it (DESIGN §6).
//
// Strategies
//   surrogate              optimise on the network, verify once on the oracle
//   surrogate-then-oracle  the network proposes; a few oracle evaluations refine locally
//                          (BOBYQA in a box of ±10 % of the range around the proposal);
//                          falls back to `oracle` if the proposal is unstable or the
//                          network and the simulator disagree beyond the tolerance
//   oracle                 optimise on the simulator directly
//   sweep                  the chapter's method: a grid of `points` Kvc on the oracle
// Settling is a constraint (DESIGN §9): an unstable gain, or a stable one whose joint never
// settles, is infeasible, never "good".
#pragma once

#include <flextune/plant/arm.hpp>
#include <flextune/surrogate/model.hpp>
#include <flextune/tune/minimize.hpp>
#include <flextune/tune/objective.hpp>

#include <string>
#include <vector>

namespace flextune::tune {

/// Caps on gains, tuned bounds and fixed values alike (|value| ≤ cap), from what the
/// simulator integrates meaningfully (measured on the default arm, 24°, Kp 600, Kd 400):
/// - Kvc: the |δ|δ̇ term makes the arm stiff for the explicit integrator, so a run's cost
///   grows with Kvc (0.03 s at 1e6, 0.14 s at 1e9, 3 s at 1e12, 28 s at 1e14, unbounded
///   beyond: 1e308 never ends), and no step of the default domain settles above ~1e7;
/// - Kd: the same stiffness (0.07 s per run at 1e5, 3.4 s at 1e7, 14 s at 1e8);
/// - Kp: every run above 1e4 diverges in the first milliseconds; the cap keeps the joint's
///   stiffness bounded for stiffer plants.
inline constexpr double kMaxAbsKvc_V_s_per_m2 = 1e9;
inline constexpr double kMaxAbsKd_V_s_per_rad = 1e5;
inline constexpr double kMaxAbsKp_V_per_rad = 1e6;
/// The cap of a gain by name ("kp", "kd", "kvc").
double gain_cap(const std::string& name);
/// Budget caps: ~3 ms per oracle run makes 1000 runs about 3 s per call; 1e5 surrogate
/// evaluations about a second; a sweep of 1e5 oracle runs about 5 minutes.
inline constexpr int kMaxOracleBudget = 1000;
inline constexpr int kMaxSurrogateBudget = 100000;
inline constexpr long kMaxSweepEvaluations = 100000;

struct TuneRequest {
  Task task;                                 ///< θref, Mt and the fixed gains Kp, Kd
  plant::ArmParams arm;                      ///< the plant (its payload is the task's)
  std::vector<std::string> gains = {"kvc"};  ///< tuned gains
  std::vector<double> lower = {0.0};         ///< bounds per tuned gain
  std::vector<double> upper = {1e6};
  std::string strategy = "surrogate-then-oracle";
  /// "" picks the measured default for the strategy: direct-l followed by lbfgs on the
  /// surrogate, bobyqa for the oracle refinement, direct-l then a bobyqa polish for
  /// `oracle` (and the fallback to it). A named optimizer runs alone on the whole budget.
  std::string optimizer;
  int surrogate_budget = 200;  ///< surrogate evaluations for the global search, ≤ 1e5
  /// Oracle evaluations of the `oracle` strategy (global search and polish), ≤ 1000.
  int oracle_budget = 16;
  /// Of oracle_budget, the evaluations of the default's local polish (0: none).
  int oracle_polish_budget = 6;
  int refine_budget = 6;  ///< oracle evaluations of the surrogate-then-oracle refinement
  int sweep_points = 40;  ///< per gain: `sweep`, and optimizer "grid" in any strategy;
                          ///< points^gains ≤ 1e5
  /// The oracle's global search and polish see Kvc in the coordinate log(Kvc − lower +
  /// offset) (V s/m²; 0: linear): a wide range in linear coordinates starves DIRECT of
  /// points where the criterion changes. The sweep stays the chapter's linear grid.
  double kvc_log_offset = 1e4;
  double x_tolerance = 1e-4;  ///< fraction of each gain's range
  /// surrogate-then-oracle: relative |C_oracle − C_surrogate| / C_oracle above which the
  /// network is not trusted and the oracle takes over.
  double disagreement_tolerance = 0.5;
  const surrogate::Model* model = nullptr;  ///< required by the surrogate strategies
  /// The surrogate strategies refuse a model made for another plant, law, horizon or
  /// integrator than this request's oracle (surrogate/model_use.hpp); true uses it anyway,
  /// with a note in the result.
  bool allow_model_mismatch = false;

  /// Throws std::invalid_argument naming the field and its value (everything but the
  /// model, which tune() requires for the surrogate strategies).
  void validate() const;
};

struct TuneResult {
  std::vector<std::string> gain_names;
  std::vector<double> gains;       ///< the tuned values
  double kvc = 0;                  ///< convenience: the tuned Kvc (or the fixed one)
  double criterion_oracle = 0;     ///< verified on the simulator (+∞ if unstable)
  double criterion_surrogate = 0;  ///< the network's value there (NaN without a model)
  bool stable = false;             ///< the oracle's run at the gain did not diverge
  bool settled = false;            ///< ... and settled (DESIGN §9)
  bool found = false;              ///< false: no settled gain in bounds
  /// Tuned gains within 1 % of the range from a bound (the optimum may lie beyond it);
  /// each also has a note naming the bound. The range is that of the coordinate searched
  /// (logarithmic for Kvc, see kvc_log_offset; linear for the sweep).
  std::vector<std::string> at_bound;
  long oracle_evaluations = 0, surrogate_evaluations = 0;
  double wall_time_s = 0;
  std::string strategy, optimizer;
  std::string termination;  ///< the optimiser's reason, and any fallback
  std::vector<std::string> notes;

  /// A few lines for people: gain, criteria, cost, termination.
  std::string report() const;
};

std::vector<std::string> strategy_names();

/// Thread-safe: every call owns its objectives; the model is only read.
TuneResult tune(const TuneRequest& request);

}  // namespace flextune::tune
