// The learning loop (DESIGN §11): a surrogate-managed search that spends as few oracle runs
// as it can on one problem, with no surrogate built beforehand.
//
//   1. An initial design: a Latin hypercube of `initial_points` runs in the search's unit
//      cube (SearchCoordinates: Kvc in its log coordinate), data::unit_design's (the best of
//      several by maximin), drawn from `seed` by its portable generator: the same points
//      with every standard library (<random>'s distributions are not specified bit for bit).
//   2. Anchored committees (surrogate/anchored_committee.hpp) fitted on the runs so far:
//      f = log J and each requirement's excess (≤ 0 holds) on the settled runs: the
//      objective's own (Evaluation::requirement_excess) where it has one, else relative;
//      once a run has not settled, one more on the label +1 settled / −1 not, whose mean
//      crosses 0 at the stability cliff. (Measured against entering an unsettled run as
//      "f at least the worst settled f", as the global surrogate's training does: the same
//      figures on 72 tasks of the arm, and on a bowl whose minimum lies beyond a cliff the
//      censored fit stopped with J 1.1 % above the value at the cliff, the label committee 0.1 %.)
//      Or, with LearnModel::kriging, ordinary kriging in place of each committee
//      (surrogate/kriging.hpp): its standard error, zero at a run, is the uncertainty; its
//      probe in the trust region is the point of largest expected improvement there, and a
//      step that gained is followed by another (without requirements, only one that promises
//      0.2 of the tolerance; docs/tuning.md, "Kriging as the loop's model").
//   3. Infill: the point of largest expected improvement of f over the best accepted run,
//      times the probability that the run settles and every requirement holds
//      (Schonlau's constrained EI; the global step keeps 0.02 of the cube from every run),
//      from the committee's mean and spread, maximised by DIRECT-L and polished by BOBYQA.
//      When no accepted run exists yet, the probability alone is maximised.
//   4. When the largest expected improvement is below `improvement_tolerance`, a trust-
//      region step instead: the committee, shifted to match the oracle at the best run (a
//      zeroth-order additive correction; the oracle has no gradient), minimised where the
//      settling committee predicts a settled run, in a box
//      of half-width `radius` around it, each requirement aimed 1e-3 inside its bound (a
//      step aimed at a bound read on the metrics' grid landed a grid step beyond it); the
//      ratio of actual to predicted decrease updates
//      the radius as Dakota's surrogate-based local method does (below 0.25: × 0.25; above
//      0.75 with the step on the box's edge: × 2).
//   5. Batches of q points: the first as above, the others by the constant liar (the
//      committee refitted with the points chosen so far at their predicted value), all q
//      run together (Objective::evaluate_all: the batch oracle).
//
// It stops, and says why (LearnStop), when the committee agrees that no step can improve
// f by the tolerance: the largest expected improvement and the trust-region step's
// predicted decrease both below it, and the members' spread below it everywhere in the
// trust region (else the point of widest spread is run: a probe; without it the loop
// stopped 1.3 % short of optima the committee had extrapolated past), when
// the trust region falls below `min_radius`, after `patience` trust-region steps in a row
// that did not improve the best by the tolerance (Dakota's soft convergence; a global step
// that finds nothing better still teaches the committee about a region, so it does not
// count: at a stability cliff most do not settle), or when the budget is
// spent. Every decision depends only on the runs' results and the seed, so a rerun that
// is served the same results (the evaluation archive) takes the same path.
//
// Kept after measuring a rule that stops sooner (docs/tuning.md, "Stopping sooner"): EI on
// the spread × 7, at most one probe, trust-region steps only beyond the committee's error
// at the region's runs. Chosen on learn_loop seeds 11, 13, 14 it spent ~2.2 runs a task
// fewer there (7.0-7.6 against 9.4-10.0) with 24/24 on each, but on fresh seeds 25 and 26
// 24/24 and 23/24 (this rule: 24/24 on both), and 22/24 on seed 24: not adopted.
// Kept again after measuring a spread calibrated on the loop's own runs (docs/tuning.md,
// "Stopping sooner, calibrated"; the code is commit 661a981, reverted by the next): the
// ratio of the errors to the spread, prequential (each run against the committee that
// chose it) or leave-one-out, as the factor in EI and in a lower confidence bound that
// decides the probe, or a floor growing with the distance to the nearest run. On the
// choosing seeds 11, 13, 14, 31-33 (learn_loop, 144 tasks; this rule: 141 within 1 %, 10.1
// runs spent mean) they kept 135-143 of 144 at 8.6-10.5 runs; only the fixed × 7 kept 144
// (8.0 runs; 8.7 without the residual test), and it lost 3 of 96 on seeds 23-26 (this
// rule: 0), so nothing was adopted.
// Fresh seeds 27-30: fixed × 7 96/96, 7.9 runs; this rule 95/96, 9.8.
#pragma once

#include <flextune/surrogate/anchored_committee.hpp>
#include <flextune/surrogate/kriging.hpp>
#include <flextune/tune/minimize.hpp>
#include <flextune/tune/objective.hpp>

#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace flextune::tune {

/// The model the loop fits to its runs (for J, each requirement and settling).
enum class LearnModel {
  committee,  ///< anchored committee of small networks (surrogate/anchored_committee.hpp)
  kriging,    ///< ordinary kriging, Matérn 5/2 (surrogate/kriging.hpp)
};
/// "committee", "kriging".
std::string_view learn_model_name(LearnModel model);
/// Every model's name, in the enum's order.
std::vector<std::string> learn_model_names();
/// The model of that name; throws std::invalid_argument naming the names otherwise.
LearnModel learn_model_from_name(std::string_view name);

struct LearnOptions {
  std::vector<double> lower, upper;        ///< bounds per gain, lower < upper, finite
  std::vector<double> log_offset;          ///< per gain or empty, as MinimizeOptions::log_offset
  std::vector<double> requirement_bounds;  ///< per requirement_names() entry, or empty
  int budget = 30;                         ///< oracle runs in all, initial design included (≥ 2)
  /// Initial Latin-hypercube runs (0: automatic, see initial_design_size()).
  int initial_points = 0;
  int batch = 1;  ///< q ≥ 1 points per iteration
  LearnModel model = LearnModel::committee;
  surrogate::AnchoredCommitteeOptions committee;  ///< for LearnModel::committee
  surrogate::KrigingOptions kriging;              ///< for LearnModel::kriging
  /// Refit each committee from its last weights (true) or from its anchors.
  bool warm_start = true;
  /// In f = log J: 1e-3 is an expected gain of 0.1 % in J.
  double improvement_tolerance = 1e-3;
  /// Trust region half-widths in the unit cube.
  double initial_radius = 0.25, min_radius = 1e-3;
  int patience = 5;  ///< trust-region steps in a row without improvement before stopping (≥ 1)
  unsigned long long seed = 1;
  /// Called after each batch of oracle runs with the runs made so far and the budget (for
  /// a progress line; the loop may stop before the budget). Does not change the path.
  std::function<void(int runs, int budget)> progress;
  /// Throws std::invalid_argument naming the field, its value and the rule.
  void validate(std::size_t dimension) const;
};

/// The automatic initial design: 3 for one gain, (n + 1)(n + 2)/2 for n gains (Dakota's
/// EGO: the points a quadratic needs).
int initial_design_size(std::size_t dimension);

enum class LearnStop {
  converged,    ///< no step is expected to improve J by the tolerance
  radius,       ///< the trust region fell below min_radius
  no_progress,  ///< `patience` trust-region steps in a row without improvement
  budget,       ///< every oracle run of the budget spent
  /// An accepted run has J = 0 (at most 1e-300, where the loop's log J is capped): the
  /// objective is never negative (a negative J is not a settled run), so no run can do better.
  zero_objective,
};
/// "converged", "trust-region-minimum", "no-progress", "budget", "zero-objective".
std::string_view learn_stop_name(LearnStop stop);
/// A sentence for reports.
std::string_view learn_stop_description(LearnStop stop);

struct LearnResult {
  MinimizeResult best;  ///< the best accepted run (or the least violating one)
  LearnStop stop = LearnStop::budget;
  int initial_points = 0;                ///< runs of the initial design
  int iterations = 0;                    ///< infill iterations after the initial design
  int global_steps = 0;                  ///< points chosen by expected improvement
  int local_steps = 0;                   ///< trust-region steps
  int restoring_steps = 0;               ///< trust-region steps before any run was accepted
  double last_expected_improvement = 0;  ///< the largest, at the last iteration (log J)
  double radius = 0;                     ///< the trust region's at the end
  /// The convergence history, one entry per oracle run: best_after[k] is the best accepted
  /// J after k + 1 runs (+∞ while none is accepted).
  std::vector<double> best_after;
};

/// Minimises objective (J and its requirements) within the bounds on as few evaluations
/// as it can; every evaluation goes through objective.evaluate_all in batches.
LearnResult learn_minimize(const Objective& objective, const LearnOptions& options);

}  // namespace flextune::tune
