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
// Stability is a constraint: an unstable gain is infeasible, never "good".
#pragma once

#include <flextune/plant/arm.hpp>
#include <flextune/surrogate/model.hpp>
#include <flextune/tune/minimize.hpp>
#include <flextune/tune/objective.hpp>

#include <string>
#include <vector>

namespace flextune::tune {

struct TuneRequest {
  Task task;                                 ///< θref, Mt and the fixed gains Kp, Kd
  plant::ArmParams arm;                      ///< the plant (its payload is the task's)
  std::vector<std::string> gains = {"kvc"};  ///< tuned gains
  std::vector<double> lower = {0.0};         ///< bounds per tuned gain
  std::vector<double> upper = {1e6};
  std::string strategy = "surrogate-then-oracle";
  /// "" picks the measured default for the strategy: direct-l followed by lbfgs on the
  /// surrogate, bobyqa for the oracle refinement, direct-l for `oracle`.
  std::string optimizer;
  int surrogate_budget = 200;  ///< surrogate evaluations for the global search
  int oracle_budget = 12;      ///< oracle evaluations of the `oracle` strategy
  int refine_budget = 6;       ///< oracle evaluations of the surrogate-then-oracle refinement
  int sweep_points = 40;       ///< per gain: `sweep`, and optimizer "grid" in any strategy
  double x_tolerance = 1e-4;   ///< fraction of each gain's range
  /// surrogate-then-oracle: relative |C_oracle − C_surrogate| / C_oracle above which the
  /// network is not trusted and the oracle takes over.
  double disagreement_tolerance = 0.5;
  const surrogate::Model* model = nullptr;  ///< required by the surrogate strategies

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
  bool stable = false;
  bool found = false;  ///< false: no stable gain in bounds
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
