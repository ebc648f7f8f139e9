// The learning loop (DESIGN §11): a surrogate-managed search that spends as few oracle runs
// as it can on one problem, with no surrogate built beforehand.
//
//   1. An initial design: a Latin hypercube of `initial_points` runs in the search's unit
//      cube (SearchCoordinates: Kvc in its log coordinate), data::unit_design's (the best of
//      several by maximin), drawn from `seed` by its portable generator: the same points
//      with every standard library (<random>'s distributions are not specified bit for bit).
//   2. Anchored committees (surrogate/anchored_committee.hpp) fitted on the runs so far:
//      f = log J and each requirement's relative excess (≤ 0 holds) on the settled runs;
//      once a run has not settled, one more on the label +1 settled / −1 not, whose mean
//      crosses 0 at the stability cliff. (Measured against entering an unsettled run as
//      "f at least the worst settled f", as the global surrogate's training does: the same
//      figures on 72 tasks of the arm, and on a bowl whose minimum lies beyond a cliff the
//      censored fit stopped with J 1.1 % above the value at the cliff, the label committee 0.1 %.)
//   3. Infill: the point of largest expected improvement of f over the best accepted run,
//      times the probability that the run settles and every requirement holds
//      (Schonlau's constrained EI; the global step keeps 0.02 of the cube from every run),
//      from the committee's mean and its spread times `spread_scale` (7), maximised by
//      DIRECT-L and polished by BOBYQA. When no accepted run exists yet, the probability
//      alone is maximised. The scale: a few runs' committee is confidently wrong between
//      them — read from traces, the probes that found a better basin ran where the mean
//      was 9 to 89 spreads above the best — and EI on the bare spread stopped early.
//   4. When the largest expected improvement is below `improvement_tolerance`, a trust-
//      region step instead: the committee, shifted to match the oracle at the best run (a
//      zeroth-order additive correction; the oracle has no gradient), minimised where the
//      settling committee predicts a settled run, in a box
//      of half-width `radius` around it; the ratio of actual to predicted decrease updates
//      the radius as Dakota's surrogate-based local method does (below 0.25: × 0.25; above
//      0.75 with the step on the box's edge: × 2).
//   5. Batches of q points: the first as above, the others by the constant liar (the
//      committee refitted with the points chosen so far at their predicted value), all q
//      run together (Objective::evaluate_all: the batch oracle).
//
// It stops, and says why (LearnStop), when the committee agrees that no step can improve
// f by the tolerance: `converged` needs all three of
//   - the largest expected improvement (with the scaled spread) below the tolerance;
//   - the trust-region step's predicted decrease below half the tolerance (the committee
//     mispredicts near the optimum: on a bowl it saw 9.5e-4 in a step worth 1.5e-3), or
//     below the corrected committee's largest error at the runs inside the region (a
//     decrease it cannot resolve: such steps failed two or three times in a row, each
//     shrinking the region, before the loop gave up on them);
//   - the point of the trust region where the members disagree most run once (a probe),
//     unless they agree there to the tolerance, or its mean is more than 100 spreads above
//     the best (the two probes that mattered were at 36 and 51; learn.cpp, kProbeMargin).
//     One probe, not one per claim: the rule before ran 1.3-2.2 probes a task after its
//     final best, at points whose mean was tens to a thousand spreads above it.
// It also stops when the trust region falls below `min_radius`, after `patience`
// trust-region steps in a row that did not improve the best by the tolerance (Dakota's soft
// convergence; a global step that finds nothing better still teaches the committee about a
// region, so it does not count: at a stability cliff most do not settle), or when the
// budget is spent.
//
// Chosen on benchmarks/learn_loop's one-gain tasks, seeds 11, 13 and 14 (24 tasks each),
// runs spent mean / worst and tasks within 1 % of J*: the rule before (EI on the bare
// spread, a probe at every claim until the spread was below the tolerance everywhere in
// the region, steps trusted down to the tolerance) 9.96 / 17, 9.38 / 15, 9.79 / 15 with
// 24, 23, 23 of 24; this rule 7.29 / 11, 7.62 / 12, 7.04 / 12 with 24, 24, 24 (with the
// whole tolerance for the step: 7.29, 7.58, 7.08 runs, but 0.15 % above J* on the bowl of
// test_learn, whose claim is 0.1 %). Measured on
// the way (the same seeds; "72" is 24 of 24 on all three): with the other parts as here,
// scale 5 also 72 (7.0-7.5 runs); without the margin, scale 6 72 (7.3-7.9), 10 71
// (8.4-9.0); without the residual test and the margin
// scale 5 lost a task and 7 did not (8.2-8.5 runs), so 7; the one probe without the
// 100-spread margin 7.5-8.0 runs; no probe 6.2-6.4 runs but 70; EI on the bare spread with
// no probe, or with EI in place of the spread at the probe, 5.3-6.0 runs but 59; patience 3
// or 4 with the rule before 8.7-9.7 runs, 70; with the scale and one probe (no residual
// test, no margin), tolerance 2e-3 7.6-8.1 runs, 72, and an initial design of 2 8.6-9.0, 69.
// The residual test costs precision, not success: without it 7.7-8.5 runs, 72, mean regret
// 0.03-0.06 % against 0.06-0.11 % with it.
//
// Every decision depends only on the runs' results and the seed, so a rerun that
// is served the same results (the evaluation archive) takes the same path.
#pragma once

#include <flextune/surrogate/anchored_committee.hpp>
#include <flextune/tune/minimize.hpp>
#include <flextune/tune/objective.hpp>

#include <string_view>
#include <vector>

namespace flextune::tune {

struct LearnOptions {
  std::vector<double> lower, upper;        ///< bounds per gain, lower < upper, finite
  std::vector<double> log_offset;          ///< per gain or empty, as MinimizeOptions::log_offset
  std::vector<double> requirement_bounds;  ///< per requirement_names() entry, or empty
  int budget = 30;                         ///< oracle runs in all, initial design included (≥ 2)
  /// Initial Latin-hypercube runs (0: automatic, see initial_design_size()).
  int initial_points = 0;
  int batch = 1;  ///< q ≥ 1 points per iteration
  surrogate::AnchoredCommitteeOptions committee;
  /// Refit each committee from its last weights (true) or from its anchors.
  bool warm_start = true;
  /// In f = log J: 1e-3 is an expected gain of 0.1 % in J.
  double improvement_tolerance = 1e-3;
  /// Trust region half-widths in the unit cube.
  double initial_radius = 0.25, min_radius = 1e-3;
  int patience = 5;  ///< trust-region steps in a row without improvement before stopping (≥ 1)
  /// The committee's spread is multiplied by this in the expected improvement ([1, 100]).
  double spread_scale = 7;
  /// Probes (the point of widest disagreement, run before the loop stops converged) at most.
  int probes = 1;
  unsigned long long seed = 1;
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
};
/// "converged", "trust-region-minimum", "no-progress", "budget".
std::string_view learn_stop_name(LearnStop stop);
/// A sentence for reports.
std::string_view learn_stop_description(LearnStop stop);

struct LearnResult {
  MinimizeResult best;  ///< the best accepted run (or the least violating one)
  LearnStop stop = LearnStop::budget;
  int initial_points = 0;  ///< runs of the initial design
  int iterations = 0;      ///< infill iterations after the initial design
  int global_steps = 0;    ///< points chosen by expected improvement
  int local_steps = 0;     ///< trust-region steps (probes included)
  int probes = 0;          ///< of those, probes
  double last_expected_improvement =
      0;              ///< the largest, at the last iteration (log J, scaled spread)
  double radius = 0;  ///< the trust region's at the end
  /// The convergence history, one entry per oracle run: best_after[k] is the best accepted
  /// J after k + 1 runs (+∞ while none is accepted).
  std::vector<double> best_after;
};

/// Minimises objective (J and its requirements) within the bounds on as few evaluations
/// as it can; every evaluation goes through objective.evaluate_all in batches.
LearnResult learn_minimize(const Objective& objective, const LearnOptions& options);

}  // namespace flextune::tune
