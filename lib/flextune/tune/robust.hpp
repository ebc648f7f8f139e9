// Robust tuning (DESIGN §10): gains that are good over an uncertainty set of payloads and
// plant parameters, not at one point, verified on the simulator.
//
// The robust objective of gains K over the set's samples p_1..p_M folds the per-sample
// objectives J(K; p_i) (worst case, mean, mean + k·std, CVaR_α: uncertainty.hpp); every
// requirement holds at every sample, and so does settling (SDO's semantics).
//
// The loop (surrogate-then-oracle, the default; docs/tuning.md "Robust tuning" has the
// measurements behind each choice):
//   1. the network's robust optimum over the samples (DIRECT-L, then BOBYQA, or COBYLA
//      with requirements) — the whole set costs M network evaluations per candidate;
//   2. corrected steps: the oracle runs the samples at the candidate, each sample's
//      network is made to agree with it there — zeroth order at one point (J scaled,
//      requirements shifted), a secant along the last step at two — and step 1 runs on the
//      corrected networks; after the first step only the samples the worst case or CVaR
//      depends on run. The steps end when the candidate stops moving, the corrected
//      networks promise < 0.1 %, or after `corrections`; on one gain a parabola through the
//      best three points the oracle checked has the last word;
//   3. verification that does not trust the samples: the oracle searches the set for its
//      worst point at the candidate — on one parameter Brent's method between the worst
//      sample's neighbours (one run when it is an end of the range), on several BOBYQA
//      from the two worst samples; for the worst case a point worse than the set's worst
//      by more than `worst_case_tolerance` joins the set and the loop goes back to 1
//      (systune's robust loop); a point that breaks settling or a requirement joins it for
//      every measure. The mean, mean + k·std and CVaR are evaluated on a denser
//      verification set (`verification_points`), which gives the reported figure and
//      checks the requirements between the samples.
//   The rounds end when nothing joins the set, or after max_rounds.
// The `oracle` strategy runs the same rounds with the oracle in step 1 (no step 2); it is
// the only one, with `sweep` (the chapter's grid over the robust objective), for uncertain
// plant parameters other than the payload, which the network does not take as inputs.
#pragma once

#include <flextune/tune/tune.hpp>
#include <flextune/tune/uncertainty.hpp>

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace flextune::tune {

struct RobustRequest {
  /// The problem at the nominal point (its task and plant), its gains, bounds, objective,
  /// requirements, strategy, model and budgets. The model must have payload_kg as an input
  /// covering the set's payload range.
  TuneRequest nominal;
  UncertaintySet uncertainty;
  RobustObjectiveSpec robust;
  /// Relative: a point of the set worse than the samples' worst by more than this is added.
  double worst_case_tolerance = 1e-3;
  int max_rounds = 4;  ///< of steps 1–3, ≥ 1
  /// Corrected steps per round (each one oracle run per sample), ≥ 0.
  int corrections = 3;
  /// Oracle runs of one worst-point search: 1 parameter: golden-section steps; several:
  /// BOBYQA evaluations from each of the two worst samples. 0: automatic (8, and 10 per
  /// parameter).
  int worst_search_budget = 0;
  /// The measures other than the worst case are the set's by definition, and a set of M
  /// samples estimates them coarsely (CVaR_0.8 of 10 samples is the mean of the worst 2):
  /// the answer is verified on a denser set of this many points — a grid with the ends for
  /// one parameter, a Latin hypercube (seed + 1) for several — which gives the reported
  /// robust objective, and any of whose points that fails to settle or breaks a requirement
  /// joins the set. 0: automatic, max(26, 2.5 M), for CVaR_α on one parameter raised to
  /// the least N with (1 − α)(N − 1) whole (31 for α = 0.8 at its automatic M = 11).
  /// (Measured on benchmarks/robust_tune
  /// --seed 1, CVaR_0.8 reported on 26 grid points is within 0.05 % of a 101-point grid's;
  /// on 28, which would hold a 10-point grid's samples and share their runs, 0.85 %: the
  /// ⌈(1 − α)M⌉ share jumps with M.) Points that coincide with samples share their runs.
  /// The worst case uses it only to check requirements (its verification is the
  /// worst-point search, which maximises J, not a requirement's metric).
  int verification_points = 0;
  /// Also tune the nominal problem (tune()) and report both gains across the set.
  bool compare_nominal = true;
  /// Points of the curve across the first uncertain parameter (payload first) reported
  /// for both gains (oracle and network); 0: none.
  int curve_points = 26;

  /// Throws std::invalid_argument naming the field (and the nominal request's rules).
  void validate() const;
};

/// One point of the set with what the oracle said there at the robust gains.
struct RobustSample {
  std::vector<double> parameters;  ///< uncertainty.parameters order
  double objective_oracle = 0;     ///< J there (+∞ unstable or unsettled)
  double objective_surrogate = 0;  ///< the network's (NaN without)
  bool settled = false;
  std::vector<double> requirement_values;  ///< the oracle's, request order
  bool added = false;                      ///< found by a worst-point search (not drawn)
};

/// J across the first uncertain parameter for one set of gains.
struct RobustCurve {
  std::string parameter;
  double nominal = 0;                     ///< the parameter's nominal value
  std::vector<double> values;             ///< the parameter
  std::vector<double> oracle, surrogate;  ///< J (+∞ unsettled; surrogate NaN without)
};

struct RobustRound {
  std::vector<double> gains;
  double robust_objective_oracle = 0;  ///< over the set as it was in this round
  std::vector<double> worst_point;     ///< the worst point the search found
  double worst_objective = 0;
  bool added = false;           ///< the worst point joined the set
  long oracle_evaluations = 0;  ///< by this round
};

struct RobustSummary {
  /// The robust answer as tune() reports one: gains, objective_oracle (J at the nominal
  /// task and plant at the robust gains), requirements (the worst over the set: bound,
  /// oracle, margin, holds at every sample), feasible (settled and every requirement at
  /// every sample), at_bound, evaluations (every oracle run of the robust tuning, not the
  /// nominal comparison's), stages, notes.
  TuneSummary tuned;
  std::vector<std::string> parameter_names;
  RobustObjectiveSpec robust;
  /// The measure on the oracle: over the verification set (RobustRequest::
  /// verification_points), or for the worst case over the final set and the searched points.
  double robust_objective_oracle = 0;
  double robust_objective_samples = 0;    ///< the measure over the final tuning set
  double robust_objective_surrogate = 0;  ///< the network's measure over it (NaN without)
  /// The worst point found (the set's worst sample or a searched point) and J there.
  std::vector<double> worst_case_parameters;
  double worst_case_objective = 0;
  std::vector<RobustSample> samples;       ///< the final set at the robust gains
  std::vector<RobustSample> verification;  ///< the verification set there (if used)
  std::vector<RobustRound> rounds;
  /// The nominal comparison (compare_nominal): tune() of the nominal problem, and its
  /// gains' robust objective over the same final set.
  bool has_nominal = false;
  TuneSummary nominal;
  double nominal_robust_objective_oracle = 0;
  /// J at the nominal point: robust gains / nominal gains − 1 (the price of robustness).
  double price_of_robustness = 0;
  RobustCurve robust_curve, nominal_curve;  ///< across the first parameter
  /// Oracle evaluations of the report beside the tuning's (tuned.oracle_evaluations) and
  /// the nominal tune()'s: the nominal gains over the final set and the curves' points.
  long report_oracle_evaluations = 0;
  /// Of report_oracle_evaluations: those the archive answered.
  long report_archive_hits = 0;
  /// Every oracle evaluation of the call: the tuning's, the nominal tune()'s and the
  /// report's (archive hits included, as in oracle_evaluations).
  long total_oracle_evaluations() const {
    return tuned.oracle_evaluations + (has_nominal ? nominal.oracle_evaluations : 0) +
           report_oracle_evaluations;
  }
  /// Of total_oracle_evaluations(): those the archive answered, and the runs simulated.
  long total_archive_hits() const {
    return tuned.archive_hits + (has_nominal ? nominal.archive_hits : 0) + report_archive_hits;
  }
  long total_oracle_runs() const { return total_oracle_evaluations() - total_archive_hits(); }

  std::string full_report() const;
  /// tune()'s JSON with `robust` (the measure), `uncertain` (names and ranges),
  /// `robust_objective_oracle`, `robust_objective_surrogate`, `worst_case` ({parameters:
  /// name → value, objective}), `samples`, `rounds`, and `nominal` ({gains,
  /// objective_oracle, robust_objective_oracle, price_of_robustness}) when compared, and
  /// `total_oracle_evaluations`, `total_archive_hits` and `total_oracle_runs` (the
  /// functions of those names).
  nlohmann::json to_json() const;
};

/// Thread-safe as tune(). The oracle runs of each candidate's samples run in parallel.
RobustSummary tune_robust(const RobustRequest& request);

/// Plots J against the first uncertain parameter for the robust and the nominal gains
/// (oracle solid, network dashed), the set's samples and the worst point marked. PNG or
/// SVG by the extension. Needs curve_points > 0.
void plot_robust_curves(const RobustSummary& summary, const std::string& output,
                        const std::string& title);

}  // namespace flextune::tune
