// tune(): the stages of each strategy (the top of tune.hpp), verification and the report.
#include <flextune/surrogate/model_use.hpp>
#include <flextune/tune/archived_objective.hpp>
#include <flextune/tune/refinement.hpp>
#include <flextune/tune/tune.hpp>
#include <flextune/util/joined.hpp>
#include <flextune/util/number_text.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>

namespace flextune::tune {

namespace {

double first_kvc(const std::vector<std::string>& names, const std::vector<double>& x,
                 const control::Gains& fixed) {
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == "kvc") return x[i];
  }
  return fixed.kvc_V_s_per_m2;
}

// The learn loop's stop as the stages report it (a switch: a new stop must be mapped).
Termination termination_of(LearnStop stop) {
  switch (stop) {
    case LearnStop::converged:
    case LearnStop::zero_objective:  // nothing can improve J = 0: the loop's own convergence
      return Termination::converged;
    case LearnStop::radius:
      return Termination::x_tolerance;
    case LearnStop::no_progress:
      return Termination::f_tolerance;
    case LearnStop::budget:
      return Termination::budget;
  }
  throw std::logic_error("an unknown learn stop");
}

// A custom objective seen through the request's requirements: its requirement values
// picked by name, in request order (it may compute more metrics than are bounded). Its
// batches go to its own evaluate_all (a user's parallel oracle), and it counts the runs
// that broke the contract J >= 0 (failed points to every strategy) for the report.
class RequirementView final : public Objective {
 public:
  RequirementView(const Objective& inner, const std::vector<std::string>& requirements)
      : Objective(inner.gain_names(), requirements), inner_(inner) {
    const auto& names = inner.requirement_names();
    for (const auto& r : requirements) {
      pick_.push_back(
          static_cast<std::size_t>(std::find(names.begin(), names.end(), r) - names.begin()));
    }
  }
  Evaluation evaluate(const double* gains) const override {
    count();
    return viewed(inner_.evaluate(gains));
  }
  std::vector<Evaluation> evaluate_all(
      const std::vector<std::vector<double>>& points) const override {
    std::vector<Evaluation> all = inner_.evaluate_all(points);
    if (all.size() != points.size()) {
      throw std::logic_error("the custom objective's evaluate_all returned " +
                             std::to_string(all.size()) + " evaluations for " +
                             std::to_string(points.size()) + " points");
    }
    for (Evaluation& e : all) {
      count();
      e = viewed(std::move(e));
    }
    return all;
  }
  /// Runs that returned a negative J.
  long negative_objectives() const { return negative_.load(); }

 private:
  Evaluation viewed(Evaluation e) const {
    if (e.objective < 0) ++negative_;
    e.requirement_values = picked(e.requirement_values, "requirement values", "");
    // Its own excesses too, by the same names.
    if (!e.requirement_excess.empty()) {
      e.requirement_excess =
          picked(e.requirement_excess, "own requirement excesses", " (one each, or none)");
    }
    return e;
  }

  // One entry per inner name in, the request's requirements' entries out.
  std::vector<double> picked(const std::vector<double>& all, const std::string& what,
                             const std::string& rule) const {
    if (all.size() != inner_.requirement_names().size()) {
      throw std::logic_error("the custom objective returned " + std::to_string(all.size()) + " " +
                             what + " for its " +
                             std::to_string(inner_.requirement_names().size()) + " names" + rule);
    }
    std::vector<double> out;
    for (std::size_t k : pick_) out.push_back(all[k]);
    return out;
  }

  const Objective& inner_;
  std::vector<std::size_t> pick_;
  mutable std::atomic<long> negative_{0};
};

// One tune() call: the objectives it owns, the search options all stages share, and the
// summary it fills in, stage by stage.
class Tuning {
 public:
  explicit Tuning(const TuneRequest& request)
      : request_(request), budgets_(resolve_budgets(request)) {
    summary_.strategy = request.strategy;
    summary_.gain_names = request.gains;
    summary_.objective_surrogate = std::numeric_limits<double>::quiet_NaN();
    make_objectives();
    make_options();
  }

  TuneSummary run() {
    MinimizeResult best;
    switch (request_.strategy) {
      case Strategy::sweep:
        best = run_stage(Stage::search, Evaluator::oracle, sweep_options_);
        break;
      case Strategy::oracle:
        best = run_oracle();
        break;
      case Strategy::surrogate:
        best = propose();
        break;
      case Strategy::surrogate_then_oracle:
        best = propose_then_refine();
        break;
      case Strategy::learn:
        best = run_learn();
        break;
    }
    if (!summary_.stages.empty()) summary_.termination = summary_.stages.back().termination;
    report(best);
    return std::move(summary_);
  }

 private:
  void make_objectives() {
    for (const auto& r : request_.requirements) {
      requirement_names_.push_back(r.metric);
      bounds_.push_back(r.upper_bound);
    }
    // The oracle: the user's own objective, or the simulator of the request's plant.
    if (request_.custom_oracle == nullptr) {
      std::vector<sim::Metric> metrics;
      for (const auto& r : request_.requirements) metrics.push_back(sim::parse_metric(r.metric));
      builtin_ = std::make_unique<OracleObjective>(request_.arm, request_.task, request_.gains,
                                                   request_.law, request_.simulation_options(),
                                                   request_.objective, metrics);
    } else {
      custom_ = std::make_unique<RequirementView>(*request_.custom_oracle, requirement_names_);
    }
    if (builtin_ && request_.archive != nullptr) {
      archived_ = std::make_unique<ArchivedObjective>(*builtin_, *request_.archive);
    }
    oracle_ = archived_  ? static_cast<const Objective*>(archived_.get())
              : builtin_ ? static_cast<const Objective*>(builtin_.get())
                         : custom_.get();

    // The network only for the strategies that use it (an oracle run has no domain limit).
    if (!uses_surrogate(request_.strategy)) return;
    if (builtin_) {
      const std::string mismatch = surrogate::check_model_use(*request_.model, request_.model_use(),
                                                              request_.allow_model_mismatch);
      if (!mismatch.empty()) summary_.notes.push_back(mismatch);
    }
    surrogate_ = std::make_unique<SurrogateObjective>(
        *request_.model, request_.task, request_.gains,
        builtin_ ? request_.objective : std::vector<ObjectiveTerm>{{sim::Metric::criterion, 1.0}},
        requirement_names_, builtin_ != nullptr);
    surrogate_->require_bounds_in_domain(request_.lower, request_.upper);
  }

  void make_options() {
    base_ = base_search_options(request_);
    // The local method of every default: BOBYQA models the objective best, but knows no
    // constraints; with requirements, COBYLA takes them as constraints.
    local_method_ = bounds_.empty() ? Optimizer::bobyqa : Optimizer::cobyla;
    sweep_options_ = base_;
    sweep_options_.optimizer = Optimizer::grid;
    sweep_options_.log_offset.clear();  // the chapter's linear grid
    sweep_options_.max_evaluations = request_.sweep_points;
  }

  const Objective& on(Evaluator e) const {
    return e == Evaluator::oracle ? *oracle_ : static_cast<const Objective&>(*surrogate_);
  }

  // minimize() as one stage of the summary.
  MinimizeResult run_stage(Stage stage, Evaluator evaluator, const MinimizeOptions& options) {
    MinimizeResult r = minimize(on(evaluator), options);
    summary_.stages.push_back({stage, evaluator, options.optimizer, r.evaluations, r.termination});
    return r;
  }

  // The `oracle` strategy (and the fallback to it). The default: DIRECT-L on the budget less
  // the polish, then the local method from its best point — DIRECT finds the basin quickly
  // but converges slowly inside it.
  MinimizeResult run_oracle() {
    MinimizeOptions o = base_;
    o.optimizer = request_.optimizer.value_or(Optimizer::direct_l);
    const int polish = request_.optimizer ? 0 : budgets_.oracle_polish_budget;
    o.max_evaluations = budgets_.oracle_budget - polish;
    MinimizeResult global = run_stage(Stage::search, Evaluator::oracle, o);
    if (polish == 0 || global.x.empty() || !std::isfinite(global.violation)) return global;
    if (global.feasible && global.objective <= kSmallestObjective) return global;  // J = 0
    MinimizeOptions p = base_;
    p.optimizer = local_method_;
    p.max_evaluations = polish;
    p.start = global.x;
    MinimizeResult local = run_stage(Stage::polish, Evaluator::oracle, p);
    return better_result(local, global) ? local : global;
  }

  // The learning loop on the oracle (tune/learn.hpp), in the search's coordinates.
  MinimizeResult run_learn() {
    LearnOptions o;
    o.lower = base_.lower;
    o.upper = base_.upper;
    o.log_offset = base_.log_offset;
    o.requirement_bounds = bounds_;
    o.budget = budgets_.oracle_budget;
    o.batch = request_.learn_batch;
    o.seed = request_.learn_seed;
    o.committee.seed = request_.learn_seed;
    o.model = request_.learn_model;
    o.progress = request_.learn_progress;
    const LearnResult r = learn_minimize(*oracle_, o);
    const Termination t = termination_of(r.stop);
    summary_.stages.push_back(
        {Stage::learning_loop, Evaluator::oracle, Optimizer::direct_l, r.best.evaluations, t});
    LearnReport report;
    report.stop = r.stop;
    report.model = o.model;
    report.initial_points = r.initial_points;
    report.iterations = r.iterations;
    report.global_steps = r.global_steps;
    report.local_steps = r.local_steps;
    report.restoring_steps = r.restoring_steps;
    report.last_expected_improvement = r.last_expected_improvement;
    report.trust_radius = r.radius;
    report.best_after = r.best_after;
    summary_.learn = report;
    summary_.notes.push_back("the learning loop (" + std::string(learn_model_name(o.model)) +
                             ") stopped: " + std::string(learn_stop_description(r.stop)) + " (" +
                             std::to_string(r.best.evaluations) + " oracle evaluations)");
    if (r.iterations == 0 && r.stop == LearnStop::budget) {
      const int design = initial_design_size(o.lower.size());
      summary_.notes.push_back(
          "the budget of " + std::to_string(o.budget) + " runs is not more than the initial " +
          "design's " + std::to_string(design) +
          (o.budget < design ? ": the design was cut to " + std::to_string(o.budget) + " runs"
                             : std::string()) +
          " and the model chose no point (the answer is the design's best run; a budget of " +
          std::to_string(design + 1) + " or more lets the loop learn)");
    }
    return r.best;
  }

  // Global search on the surrogate, then a local polish from its best point: L-BFGS on the
  // network's gradient, or COBYLA with the requirements as constraints.
  MinimizeResult propose() {
    MinimizeOptions o = base_;
    o.optimizer = request_.optimizer.value_or(Optimizer::direct_l);
    // A grid has sweep_points per gain in every strategy, as the option says.
    o.max_evaluations =
        o.optimizer == Optimizer::grid ? request_.sweep_points : budgets_.surrogate_budget;
    MinimizeResult proposal = run_stage(Stage::search, Evaluator::surrogate, o);
    if (request_.optimizer || !std::isfinite(proposal.violation)) return proposal;
    const bool constrained = !bounds_.empty();
    MinimizeOptions polish = base_;
    polish.optimizer = constrained ? Optimizer::cobyla : Optimizer::lbfgs;
    polish.start = proposal.x;
    polish.max_evaluations = constrained ? 400 : 50;
    polish.initial_step = 0.02;
    polish.x_tolerance = std::min(base_.x_tolerance, 1e-6);
    MinimizeResult polished = run_stage(Stage::polish, Evaluator::surrogate, polish);
    const bool as_good =
        polished.feasible == proposal.feasible && polished.objective == proposal.objective;
    return better_result(polished, proposal) || as_good ? polished : proposal;
  }

  // The proposal checked on the oracle and refined there; the oracle strategy when the
  // network is not to be trusted (Fallback says why).
  MinimizeResult propose_then_refine() {
    const MinimizeResult proposal = propose();
    if (!std::isfinite(proposal.violation)) return fall_back(Fallback::no_stable_proposal, {});
    const Evaluation check = oracle_->evaluate(proposal.x.data());
    if (!check.feasible) {
      return fall_back(check.stable() ? Fallback::proposal_unsettled : Fallback::proposal_unstable,
                       " (" + check.reason + ")");
    }
    const double disagreement = std::fabs(check.objective - proposal.objective) / check.objective;
    if (!(disagreement <= request_.disagreement_tolerance)) {
      return fall_back(Fallback::disagreement,
                       " by " + util::number_text(100 * disagreement) + " %");
    }
    RefinementSetting setting;
    setting.base = base_;
    setting.local_method = local_method_;
    setting.corrections = request_.corrections;
    setting.budget = budgets_.refine_budget;
    MinimizeResult refined =
        refine_on_oracle(*surrogate_, *oracle_, setting, as_result(proposal.x, check, bounds_),
                         check, summary_.stages);
    if (refined.feasible) return refined;
    MinimizeResult fallback = fall_back(Fallback::no_feasible_refinement, {});
    return better_result(fallback, refined) ? fallback : refined;
  }

  MinimizeResult fall_back(Fallback why, const std::string& detail) {
    summary_.fallback = why;
    summary_.notes.push_back(std::string(fallback_description(why)) + detail +
                             "; fell back to the oracle strategy");
    return run_oracle();
  }

  // Verify and report: every reported oracle value comes from the oracle at the reported
  // gains — the search's own run where the oracle searched (the same run, bit for bit), one
  // more run for the `surrogate` strategy.
  void report(const MinimizeResult& best) {
    TuneSummary& s = summary_;
    s.gains = best.x;
    s.kvc = first_kvc(request_.gains, best.x, request_.task.gains);
    Evaluation verified;
    if (request_.strategy == Strategy::surrogate) {
      verified = oracle_->evaluate(best.x.data());
      if (!verified.feasible) s.notes.push_back("verification on the oracle: " + verified.reason);
    } else if (std::isfinite(best.violation)) {
      verified.objective = best.objective;
      verified.requirement_values = best.requirement_values;
      verified.feasible = true;  // a settled point was found
      verified.unsettled = false;
    } else {
      // No settled point: tell stable from unstable at the point shown.
      verified = oracle_->evaluate(best.x.data());
    }
    s.objective_oracle = verified.objective;
    s.settled = verified.feasible;
    s.stable = verified.stable();
    std::vector<double> predicted;
    if (surrogate_) {
      const Evaluation p = surrogate_->evaluate(best.x.data());
      s.objective_surrogate = p.objective;
      predicted = p.requirement_values;
    }
    std::vector<std::string> violated;
    for (std::size_t j = 0; j < request_.requirements.size(); ++j) {
      RequirementCheck c;
      c.metric = request_.requirements[j].metric;
      c.upper_bound = request_.requirements[j].upper_bound;
      c.oracle = j < verified.requirement_values.size() ? verified.requirement_values[j]
                                                        : std::numeric_limits<double>::quiet_NaN();
      c.surrogate = j < predicted.size() ? predicted[j] : std::numeric_limits<double>::quiet_NaN();
      c.margin = c.upper_bound - c.oracle;
      c.holds = c.oracle <= c.upper_bound;
      if (!c.holds) violated.push_back(c.metric);
      s.requirements.push_back(c);
    }
    // J >= 0 is the objective's contract (Evaluation::objective): a negative J is no answer.
    const bool valid_objective = is_valid_objective(s.objective_oracle);
    s.feasible = s.settled && violated.empty() && valid_objective;
    if (s.settled && !valid_objective) {
      s.notes.push_back("the objective at the answer is " + util::number_text(s.objective_oracle) +
                        ", not a finite J >= 0: not a feasible design");
    }
    if (custom_ && custom_->negative_objectives() > 0) {
      s.notes.push_back(std::to_string(custom_->negative_objectives()) +
                        " runs of the custom objective returned a negative J, taken as failed "
                        "points (J must be >= 0)");
    }
    if (!s.settled) {
      s.notes.push_back("no settled gain found in bounds");
    } else if (!violated.empty()) {
      s.notes.push_back(
          "no design found in bounds meets every requirement; this is the least-violating one "
          "(violated: " +
          util::joined(violated) + ")");
    }
    if (s.settled) name_gains_at_bounds(best.x);
    if (builtin_) add_metrics(best.x);
    s.oracle_evaluations = oracle_->evaluations();
    s.oracle_runs = archived_ ? archived_->oracle_runs() : s.oracle_evaluations;
    s.archive_hits = archived_ ? archived_->archive_hits() : 0;
    s.surrogate_evaluations = surrogate_ ? surrogate_->evaluations() : 0;
  }

  void name_gains_at_bounds(const std::vector<double>& x) {
    for (std::size_t i = 0; i < request_.gains.size(); ++i) {
      // 1 % of the range of the coordinate searched (the log coordinate for Kvc: Kvc 2e5 in
      // [0, 1e8] is well inside, not "near 0").
      const MinimizeOptions& o = request_.strategy == Strategy::sweep ? sweep_options_ : base_;
      const double c = search_coordinate(o, i, x[i]);
      const bool low = c <= 0.01, high = c >= 0.99;
      if (!low && !high) continue;
      summary_.at_bound.push_back(request_.gains[i]);
      std::ostringstream out;
      out.precision(6);
      out << request_.gains[i] << " = " << x[i] << " is within 1 % of its "
          << (high ? "upper" : "lower") << " bound "
          << util::number_text(high ? request_.upper[i] : request_.lower[i])
          << ": the optimum may lie beyond it";
      summary_.notes.push_back(out.str());
    }
  }

  // Every metric at the answer, for the report (one more run of the built-in oracle).
  void add_metrics(const std::vector<double>& x) {
    const sim::SimulationResult all = archived_ ? archived_->simulate_all_metrics(x.data())
                                                : builtin_->simulate_all_metrics(x.data());
    for (sim::Metric m : sim::all_metrics()) {
      // A requirement's metric is shown as the run that decided it had it: the extra
      // quadratures of this run change the integrator's steps and so the last digits.
      double value = sim::metric_value(all.criteria, m);
      for (const RequirementCheck& c : summary_.requirements) {
        if (c.metric == sim::metric_name(m)) value = c.oracle;
      }
      summary_.metrics.emplace_back(std::string(sim::metric_name(m)), value);
    }
  }

  const TuneRequest& request_;
  const Budgets budgets_;
  TuneSummary summary_;
  std::vector<std::string> requirement_names_;
  std::vector<double> bounds_;
  std::unique_ptr<OracleObjective> builtin_;
  std::unique_ptr<RequirementView> custom_;
  std::unique_ptr<ArchivedObjective> archived_;  ///< builtin_ through request_.archive
  const Objective* oracle_ = nullptr;
  std::unique_ptr<SurrogateObjective> surrogate_;
  MinimizeOptions base_, sweep_options_;
  Optimizer local_method_ = Optimizer::bobyqa;
};

}  // namespace

TuneSummary tune(const TuneRequest& request) {
  request.validate();
  if (uses_surrogate(request.strategy) && request.model == nullptr) {
    throw std::invalid_argument("strategy '" + std::string(strategy_name(request.strategy)) +
                                "' needs a surrogate model");
  }
  const auto start = std::chrono::steady_clock::now();
  TuneSummary summary = Tuning(request).run();
  summary.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

}  // namespace flextune::tune
