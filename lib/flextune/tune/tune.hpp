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
//   learn                  the learning loop (tune/learn.hpp): no surrogate beforehand; a
//                          committee fitted on the oracle runs so far chooses the next ones,
//                          and the loop stops when it expects no improvement (oracle_budget
//                          caps its runs)
// Settling is a constraint (DESIGN §9): an unstable gain, or a stable one whose joint never
// settles, is infeasible, never "good".
#pragma once

#include <flextune/archive/archive.hpp>
#include <flextune/plant/arm.hpp>
#include <flextune/surrogate/model.hpp>
#include <flextune/surrogate/model_use.hpp>
#include <flextune/tune/learn.hpp>
#include <flextune/tune/minimize.hpp>
#include <flextune/tune/objective.hpp>

#include <nlohmann/json.hpp>

#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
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
/// The step a task may ask for, |θref| in [kMinAbsThetaRef_deg, kMaxAbsThetaRef_deg]:
/// below, the integrator's absolute tolerance shows in the answer (a linear run's criterion,
/// exactly ∝ θref², is off by 4e-9 at 1e-2°, 2e-7 at 1e-4°, 1e-5 at 1e-6°: measured with
/// `flextune simulate --kvc 0`); above one full turn a setpoint is not a step of this arm.
inline constexpr double kMinAbsThetaRef_deg = 1e-3;
inline constexpr double kMaxAbsThetaRef_deg = 360;
/// The cap of a gain by name ("kp", "kd", "kvc").
double gain_cap(const std::string& name);
/// Budget caps: ~3 ms per oracle run makes 1000 runs about 3 s per call; 1e5 surrogate
/// evaluations about a second; a sweep of 1e5 oracle runs about 5 minutes.
inline constexpr int kMaxOracleBudget = 1000;
/// The learn strategy refits its models after every run, so its cost grows with the square
/// of its runs: 400 runs on one gain, no run meeting a requirement, took 93 s with the
/// committee and 13 s with kriging on a 2-core machine (1000 runs: over 420 s and 189 s).
inline constexpr int kMaxLearnBudget = 400;
/// The learn strategy's rule on its oracle budget (0, automatic, passes): empty when
/// `budget` is allowed, else why not. TuneRequest::validate and the command line name the
/// field or option in front of it.
std::string learn_budget_problem(int budget);
inline constexpr int kMaxSurrogateBudget = 100000;
inline constexpr long kMaxSweepEvaluations = 100000;

/// How tune() searches (see the top of this file).
enum class Strategy { surrogate, surrogate_then_oracle, oracle, sweep, learn };
/// "surrogate", "surrogate-then-oracle", "oracle", "sweep", "learn".
std::string_view strategy_name(Strategy strategy);
/// Throws std::invalid_argument naming the value and the accepted names.
Strategy parse_strategy(std::string_view name);
std::vector<std::string> strategy_names();
/// Whether the strategy needs a surrogate model.
bool uses_surrogate(Strategy strategy);

/// A requirement: a hard upper bound on one metric (DESIGN §9): it holds when the
/// oracle's value is ≤ upper_bound. The metric is a DESIGN §9 name for the built-in
/// oracle, or one of a custom objective's requirement_names().
struct Requirement {
  std::string metric;
  double upper_bound = 0;
};

struct TuneRequest {
  Task task;                 ///< θref, Mt and the fixed gains
  plant::ArmParams arm;      ///< the plant (its payload is the task's)
  std::string law = "mpid";  ///< control::make_law name
  double t_final_s = 10.0;   ///< horizon ts of every oracle run (s)
  /// Actuator limit |u| ≤ u_max applied in the plant while tuning (V); ∞: none.
  double u_max_V = std::numeric_limits<double>::infinity();
  std::vector<std::string> gains = {"kvc"};  ///< tuned gains (any of kp, kd, kvc)
  std::vector<double> lower = {0.0};         ///< bounds per tuned gain
  std::vector<double> upper = {1e6};
  /// J = Σ weight · metric (default: the criterion alone). Not used with custom_oracle.
  std::vector<ObjectiveTerm> objective = {{sim::Metric::criterion, 1.0}};
  std::vector<Requirement> requirements;  ///< each a hard upper bound; at most one per metric
  Strategy strategy = Strategy::surrogate_then_oracle;
  /// Empty picks the measured default for the strategy: direct-l followed by lbfgs (cobyla
  /// with requirements) on the surrogate, bobyqa (cobyla) for the oracle refinement,
  /// direct-l then a bobyqa (cobyla) polish for `oracle` (and the fallback to it). A named
  /// optimizer runs alone on the whole budget.
  std::optional<Optimizer> optimizer;
  /// Surrogate evaluations for the global search, ≤ 1e5 (0: automatic — 200 for one gain
  /// without requirements, 2000 otherwise; a network evaluation costs microseconds).
  int surrogate_budget = 0;
  /// Oracle evaluations of the `oracle` strategy (global search and polish), ≤ 1000.
  /// 0: automatic — 16 for one gain without requirements (measured: benchmarks/tune_regret),
  /// else 40 per tuned gain (benchmarks/tune_requirements: 120 for three gains reach 0.02 %
  /// mean regret where 60 leave some problems without a feasible design). The `learn`
  /// strategy's cap on its runs, initial design included (0: automatic — 30 for one gain,
  /// whose 72 measured tasks stopped after at most 19; else 40 per tuned gain).
  int oracle_budget = 0;
  /// Of oracle_budget, the evaluations of the default's local polish (0: none; −1:
  /// automatic — 6 of the one-gain default 16, three eighths of a smaller one, a third
  /// otherwise).
  int oracle_polish_budget = -1;
  /// Oracle evaluations of the surrogate-then-oracle refinement (0: automatic — 6 for one
  /// gain without requirements, else 24).
  int refine_budget = 0;
  /// surrogate-then-oracle with requirements: at most this many corrected-surrogate steps
  /// open the refinement (each one oracle run, within refine_budget): the surrogate, scaled
  /// and shifted to agree with the oracle at the last point, is re-optimised under the
  /// requirements, and the oracle evaluates its optimum; COBYLA on the oracle finishes.
  int corrections = 8;
  int sweep_points = 40;  ///< per gain: `sweep`, and optimizer "grid" in any strategy;
                          ///< points^gains ≤ 1e5
  /// The oracle's global search and polish see Kvc in the coordinate log(Kvc − lower +
  /// offset) (V s/m²; 0: linear): a wide range in linear coordinates starves DIRECT of
  /// points where the criterion changes. The sweep stays the chapter's linear grid.
  double kvc_log_offset = 1e4;
  double x_tolerance = 1e-4;  ///< fraction of each gain's range
  /// The penalty per unit of relative requirement violation (MinimizeOptions).
  double violation_penalty = MinimizeOptions{}.violation_penalty;
  /// `learn`: points per batch (q ≥ 1, run together) and the seed of its initial design
  /// and committee; the answer depends on nothing else.
  int learn_batch = 1;
  unsigned long long learn_seed = 1;
  /// `learn`: the model fitted to the runs (LearnOptions::model; docs/tuning.md compares them).
  LearnModel learn_model = LearnModel::committee;
  /// `learn`: called after each batch with the oracle runs so far and the budget
  /// (LearnOptions::progress); the command line shows it on a terminal.
  std::function<void(int runs, int budget)> learn_progress;
  /// surrogate-then-oracle: relative |J_oracle − J_surrogate| / J_oracle above which the
  /// network is not trusted and the oracle takes over.
  double disagreement_tolerance = 0.5;
  /// Required by the surrogate strategies: predicts every objective term's metric and
  /// every requirement's (Model::output_names()).
  const surrogate::Model* model = nullptr;
  /// The surrogate strategies refuse a model made for another plant, law, horizon,
  /// actuator limit or integrator than this request's oracle (surrogate/model_use.hpp);
  /// true uses it anyway, with a note in the result.
  bool allow_model_mismatch = false;
  /// A user's own objective in place of the built-in oracle (the simulator of `arm`):
  /// its gain_names() must equal `gains` and every requirement must name one of its
  /// requirement_names(). It is evaluated as the oracle is (it should be exact: the
  /// answer is verified on it). With a model, that model must predict the user's
  /// objective as its output "criterion" and each requirement under its name, with an
  /// input per tuned gain (the task's inputs, theta_ref_deg and so on, only if it has them;
  /// tests/tune/test_custom_surrogate.cpp is an example).
  const Objective* custom_oracle = nullptr;
  /// The evaluation archive (docs/archive.md): every run of the built-in oracle is looked
  /// up there first and stored there when new (tune/archived_objective.hpp). nullptr: no
  /// archive (the library never opens one of its own; the command line opens the default).
  /// A custom oracle is not archived: what determines its runs is not known here.
  archive::Archive* archive = nullptr;

  /// Throws std::invalid_argument naming the field and its value (everything but the
  /// model, which tune() requires for the surrogate strategies).
  void validate() const;

  /// The options of the oracle's runs: the task's θref, the horizon, the actuator limit.
  sim::SimulationOptions simulation_options() const;
  /// The oracle a surrogate must have been made for (surrogate::check_model_use): the
  /// plant, law, horizon and actuator limit.
  surrogate::ModelUse model_use() const;
};

/// The budgets a request runs with, its automatic ones (0, or −1 for the polish) resolved.
struct Budgets {
  int surrogate_budget = 0, oracle_budget = 0, oracle_polish_budget = 0, refine_budget = 0;
};
Budgets resolve_budgets(const TuneRequest& request);

/// One requirement at the answer.
struct RequirementCheck {
  std::string metric;
  double upper_bound = 0;
  double oracle = 0;     ///< the oracle's value (NaN if the run did not reach it)
  double surrogate = 0;  ///< the surrogate's prediction (NaN without a model)
  double margin = 0;     ///< upper_bound − oracle: ≥ 0 when it holds
  bool holds = false;    ///< oracle ≤ upper_bound
};

/// What a stage of a tuning ran on.
enum class Evaluator { surrogate, oracle };
/// "surrogate", "oracle".
std::string_view evaluator_name(Evaluator evaluator);

/// The searches a tuning runs, in order (TuneSummary::stages).
enum class Stage {
  search,           ///< the global search, or the one named optimizer, or the sweep's grid
  polish,           ///< the local method from the search's best point
  corrected_steps,  ///< surrogate-then-oracle: corrected-surrogate steps, one oracle run each
  refinement,       ///< surrogate-then-oracle: a round of the local method on the oracle
  worst_search,     ///< robust tuning: the oracle's search of the set for its worst point
  learning_loop,    ///< `learn`: the loop on the oracle (its optimizer field is unused)
};
/// "search", "polish", "corrected-steps", "refinement", "worst-point-search", "learning-loop".
std::string_view stage_name(Stage stage);

struct StageReport {
  Stage stage = Stage::search;
  Evaluator evaluator = Evaluator::oracle;
  /// The method (for corrected steps: the one run on each corrected surrogate).
  Optimizer optimizer = Optimizer::direct_l;
  long evaluations = 0;  ///< of the evaluator, by this stage
  Termination termination = Termination::failure;
};

/// Why surrogate-then-oracle handed the problem to the oracle strategy.
enum class Fallback {
  none,
  no_stable_proposal,      ///< the surrogate predicts no stable gain in bounds
  proposal_unstable,       ///< its proposal diverges on the oracle
  proposal_unsettled,      ///< its proposal is stable on the oracle but does not settle
  disagreement,            ///< J on the surrogate and the oracle differ beyond the tolerance
  no_feasible_refinement,  ///< no design near the proposal meets every requirement
};
/// "none", "no-stable-proposal", "proposal-unstable", "proposal-unsettled",
/// "disagreement", "no-feasible-refinement".
std::string_view fallback_name(Fallback fallback);
/// A phrase for reports, e.g. "the surrogate's proposal is unstable on the oracle".
std::string_view fallback_description(Fallback fallback);

/// The `learn` strategy's loop: why it stopped and how it spent its runs.
struct LearnReport {
  LearnStop stop = LearnStop::budget;
  LearnModel model = LearnModel::committee;
  int initial_points = 0;  ///< the initial design's runs
  int iterations = 0, global_steps = 0, local_steps = 0, restoring_steps = 0;
  double last_expected_improvement = 0;  ///< in log J, at the last iteration
  double trust_radius = 0;               ///< at the end, in the unit cube
  /// The best accepted J after each of the loop's runs (LearnResult::best_after).
  std::vector<double> best_after;
};

struct TuneSummary {
  std::vector<std::string> gain_names;
  std::vector<double> gains;       ///< the tuned values
  double kvc = 0;                  ///< convenience: the tuned Kvc (or the fixed one)
  double objective_oracle = 0;     ///< J verified on the oracle (+∞ if unstable)
  double objective_surrogate = 0;  ///< the network's J there (NaN without a model)
  bool stable = false;             ///< the oracle's run at the gains did not diverge
  bool settled = false;            ///< ... and settled (DESIGN §9)
  /// Settled with every requirement holding on the oracle. When false, the gains are the
  /// least-violating design seen (or the best unsettled one), never presented as a success.
  bool feasible = false;
  std::vector<RequirementCheck> requirements;  ///< in request order
  /// Every DESIGN §9 metric at the answer on the built-in oracle (empty for a custom one),
  /// by name; from one more oracle run, counted in oracle_evaluations, except the
  /// requirements' metrics, which are those of `requirements` (the run that decided them).
  /// That run also integrates every quadrature, which changes the integrator's steps: its
  /// values (the criterion among them) can differ from objective_oracle in the 7th digit.
  std::vector<std::pair<std::string, double>> metrics;
  /// Tuned gains within 1 % of the range from a bound (the optimum may lie beyond it);
  /// each also has a note naming the bound. The range is that of the coordinate searched
  /// (logarithmic for Kvc, see kvc_log_offset; linear for the sweep).
  std::vector<std::string> at_bound;
  long oracle_evaluations = 0, surrogate_evaluations = 0;
  /// Of oracle_evaluations: the runs actually simulated, and those the archive answered
  /// (TuneRequest::archive; without one, oracle_runs = oracle_evaluations, no hits).
  long oracle_runs = 0, archive_hits = 0;
  double wall_time_s = 0;
  Strategy strategy = Strategy::surrogate_then_oracle;
  /// The searches that ran, in order. oracle_evaluations is the sum over the oracle
  /// stages plus the single runs outside them: surrogate-then-oracle's check of the
  /// proposal, the `surrogate` strategy's verification, the metrics run, and, when no run
  /// settled, the run at the design shown that tells stable from unstable (the same point
  /// as a search's run: an archive hit with an archive, a second simulation without).
  std::vector<StageReport> stages;
  Termination termination = Termination::failure;  ///< the last stage's
  Fallback fallback = Fallback::none;
  std::optional<LearnReport> learn;  ///< the `learn` strategy only
  std::vector<std::string> notes;

  /// The stages in one line, e.g. "surrogate direct-l 2000 (budget) > surrogate cobyla 131
  /// (x-tolerance) > oracle corrected-steps/cobyla 3 (x-tolerance) > ...".
  std::string stages_text() const;

  /// A few lines for people: gains, objective, violated requirements, cost.
  std::string brief_report() const;
  /// Everything: gains (bounds named), objective on both, each requirement with bound,
  /// oracle, surrogate, margin and verdict, the metrics at the answer, cost, notes.
  std::string full_report() const;
  /// DESIGN §8's fields: gains, objective_oracle, objective_surrogate, feasible,
  /// requirements (name → {bound, oracle, surrogate, margin, holds}), at_bound,
  /// oracle_evaluations, surrogate_evaluations, wall_time_s, strategy; and stable,
  /// settled, metrics, stages (stage, evaluator, optimizer, evaluations, termination),
  /// termination, fallback, notes (∞ and NaN as null).
  nlohmann::json to_json() const;
};

/// Thread-safe: every call owns its objectives; the model (and a custom oracle) is only read.
TuneSummary tune(const TuneRequest& request);

}  // namespace flextune::tune
