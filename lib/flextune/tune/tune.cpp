#include <flextune/surrogate/model_use.hpp>
#include <flextune/tune/tune.hpp>
#include <flextune/util/joined.hpp>
#include <flextune/util/number_text.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>

namespace flextune::tune {

namespace {

struct StrategyInfo {
  Strategy strategy;
  std::string_view name;
};
constexpr StrategyInfo kStrategies[] = {{Strategy::surrogate, "surrogate"},
                                        {Strategy::surrogate_then_oracle, "surrogate-then-oracle"},
                                        {Strategy::oracle, "oracle"},
                                        {Strategy::sweep, "sweep"}};

}  // namespace

std::string_view strategy_name(Strategy strategy) {
  for (const auto& s : kStrategies) {
    if (s.strategy == strategy) return s.name;
  }
  throw std::logic_error("unknown strategy");
}

Strategy parse_strategy(std::string_view name) {
  for (const auto& s : kStrategies) {
    if (s.name == name) return s.strategy;
  }
  throw std::invalid_argument("unknown strategy '" + std::string(name) +
                              "' (expected surrogate, surrogate-then-oracle, oracle or sweep)");
}

std::vector<std::string> strategy_names() {
  std::vector<std::string> v;
  for (const auto& s : kStrategies) v.emplace_back(s.name);
  return v;
}

bool uses_surrogate(Strategy strategy) {
  return strategy == Strategy::surrogate || strategy == Strategy::surrogate_then_oracle;
}

double gain_cap(const std::string& name) {
  if (name == "kp") return kMaxAbsKp_V_per_rad;
  if (name == "kd") return kMaxAbsKd_V_s_per_rad;
  if (name == "kvc") return kMaxAbsKvc_V_s_per_m2;
  throw std::invalid_argument("unknown gain '" + name + "' (expected kp, kd or kvc)");
}

namespace {

void require_budget(const char* name, long value, long low, long cap, const char* why) {
  if (value < low || value > cap) {
    throw std::invalid_argument(std::string(name) + " = " + std::to_string(value) +
                                ": must be >= " + std::to_string(low) +
                                " and <= " + std::to_string(cap) + " (" + why + ")");
  }
}

}  // namespace

Budgets resolve_budgets(const TuneRequest& r) {
  const bool one_gain_plain = r.gains.size() == 1 && r.requirements.empty();
  Budgets b;
  b.surrogate_budget = r.surrogate_budget > 0 ? r.surrogate_budget : one_gain_plain ? 200 : 2000;
  b.oracle_budget = r.oracle_budget > 0 ? r.oracle_budget
                    : one_gain_plain    ? 16
                                        : 40 * static_cast<int>(r.gains.size());
  if (r.oracle_polish_budget >= 0) {
    b.oracle_polish_budget = r.oracle_polish_budget;
  } else {
    b.oracle_polish_budget =
        one_gain_plain ? std::min(6, b.oracle_budget * 3 / 8) : b.oracle_budget / 3;
  }
  b.refine_budget = r.refine_budget > 0 ? r.refine_budget : one_gain_plain ? 6 : 24;
  return b;
}

void TuneRequest::validate() const {
  (void)strategy_name(strategy);
  if (gains.empty()) throw std::invalid_argument("no gain to tune");
  control::Gains probe;
  for (const auto& g : gains) set_gain(probe, g, 0.0);  // rejects unknown names
  for (std::size_t i = 0; i < gains.size(); ++i) {
    for (std::size_t k = 0; k < i; ++k) {
      if (gains[k] == gains[i]) throw std::invalid_argument("gain '" + gains[i] + "' tuned twice");
    }
  }
  if (lower.size() != gains.size() || upper.size() != gains.size()) {
    throw std::invalid_argument("bounds must have one entry per tuned gain");
  }
  for (std::size_t i = 0; i < gains.size(); ++i) {
    const double cap = gain_cap(gains[i]);
    if (!std::isfinite(lower[i]) || !std::isfinite(upper[i]) || !(lower[i] < upper[i]) ||
        std::fabs(lower[i]) > cap || std::fabs(upper[i]) > cap) {
      std::ostringstream out;
      out << "invalid bounds for " << gains[i] << ": [" << lower[i] << ", " << upper[i]
          << "] (must be finite with min < max, and |bound| <= " << cap
          << ": beyond, the simulator's runs turn stiff or diverge at once; see tune.hpp)";
      throw std::invalid_argument(out.str());
    }
  }
  // The fixed gains have the same caps (an oracle run at Kd 1e8 takes 14 s).
  for (const char* name : {"kp", "kd", "kvc"}) {
    if (std::find(gains.begin(), gains.end(), name) != gains.end()) continue;
    const double v = get_gain(task.gains, name), cap = gain_cap(name);
    if (!(std::fabs(v) <= cap)) {
      std::ostringstream out;
      out << name << " = " << v << ": must be finite with |" << name << "| <= " << cap
          << " (beyond, the simulator's runs turn stiff or diverge at once; see tune.hpp)";
      throw std::invalid_argument(out.str());
    }
  }
  // The objective: weights > 0 on distinct metrics; a custom oracle computes its own.
  if (objective.empty())
    throw std::invalid_argument("objective: no term (the default is criterion 1)");
  for (std::size_t i = 0; i < objective.size(); ++i) {
    const std::string name(sim::metric_name(objective[i].metric));
    // Bounded so that no weighted metric overflows or vanishes (a weight of 1e308 makes
    // every J infinite, one of 5e-324 every J zero: the search would be flat).
    if (!(objective[i].weight >= 1e-100 && objective[i].weight <= 1e100)) {
      throw std::invalid_argument("objective weight of " + name + " = " +
                                  util::number_text(objective[i].weight) +
                                  ": must be > 0, within [1e-100, 1e100]");
    }
    for (std::size_t k = 0; k < i; ++k) {
      if (objective[k].metric == objective[i].metric) {
        throw std::invalid_argument("objective: metric " + name + " given twice");
      }
    }
  }
  // The pd law has no vibration term: a tuned Kvc would be a flat direction reported as
  // an answer.
  if (law == "pd" && std::find(gains.begin(), gains.end(), "kvc") != gains.end()) {
    throw std::invalid_argument(
        "law 'pd' has no Kvc term: tune kp and kd with it, or use law mpid or mpid-relay");
  }
  if (custom_oracle != nullptr) {
    if (!(objective.size() == 1 && objective[0].metric == sim::Metric::criterion &&
          objective[0].weight == 1.0)) {
      throw std::invalid_argument(
          "objective terms describe the built-in oracle's objective; a custom_oracle computes "
          "its own (leave objective at its default, criterion 1)");
    }
    if (custom_oracle->gain_names() != gains) {
      const std::string have = util::joined(custom_oracle->gain_names());
      throw std::invalid_argument("custom_oracle takes the gains (" + have +
                                  "), which must equal the tuned gains in order");
    }
  }
  for (std::size_t i = 0; i < requirements.size(); ++i) {
    const Requirement& r = requirements[i];
    if (custom_oracle != nullptr) {
      const auto& names = custom_oracle->requirement_names();
      if (std::find(names.begin(), names.end(), r.metric) == names.end()) {
        const std::string have = util::joined(names);
        throw std::invalid_argument(
            "requirement on '" + r.metric + "': the custom objective computes " +
            (have.empty() ? std::string("no requirement metric") : "only " + have));
      }
    } else {
      try {
        (void)sim::parse_metric(r.metric);
      } catch (const std::invalid_argument& e) {
        throw std::invalid_argument(std::string("requirement: ") + e.what());
      }
    }
    if (!std::isfinite(r.upper_bound)) {
      throw std::invalid_argument("requirement " + r.metric + " <= " +
                                  util::number_text(r.upper_bound) + ": the bound must be finite");
    }
    for (std::size_t k = 0; k < i; ++k) {
      if (requirements[k].metric == r.metric) {
        throw std::invalid_argument("requirement on " + r.metric + " given twice");
      }
    }
  }
  if (optimizer && optimizer_needs_gradient(*optimizer) && !requirements.empty()) {
    throw std::invalid_argument("optimizer '" + std::string(optimizer_name(*optimizer)) +
                                "' follows gradients, and the requirements have none: use "
                                "cobyla, isres or direct-l with requirements");
  }
  if (optimizer && optimizer_needs_gradient(*optimizer) && !uses_surrogate(strategy)) {
    throw std::invalid_argument("optimizer '" + std::string(optimizer_name(*optimizer)) +
                                "' needs a gradient, which the oracle lacks (strategy " +
                                std::string(strategy_name(strategy)) + ")");
  }
  // 0 (−1 for the polish) is automatic; see resolve_budgets.
  require_budget("surrogate_budget", surrogate_budget, 0, kMaxSurrogateBudget,
                 "about a second of network evaluations; 0: automatic");
  require_budget("oracle_budget", oracle_budget, 0, kMaxOracleBudget,
                 "about 3 s of oracle runs; 0: automatic");
  if (oracle_polish_budget != -1) {
    const int budget = resolve_budgets(*this).oracle_budget;
    require_budget("oracle_polish_budget", oracle_polish_budget, 0, budget - 1,
                   "the polish is part of oracle_budget and leaves the global search one or "
                   "more; -1: automatic");
  }
  require_budget("refine_budget", refine_budget, 0, kMaxOracleBudget,
                 "about 3 s of oracle runs; 0: automatic");
  require_budget("corrections", corrections, 0, kMaxOracleBudget,
                 "each is one oracle run of the refinement");
  double sweep_evaluations = 1;
  for (std::size_t i = 0; i < gains.size(); ++i) sweep_evaluations *= sweep_points;
  if (sweep_points < 2 || sweep_evaluations > static_cast<double>(kMaxSweepEvaluations)) {
    throw std::invalid_argument("sweep_points = " + std::to_string(sweep_points) +
                                " per gain: must be >= 2 and make " + "at most " +
                                std::to_string(kMaxSweepEvaluations) +
                                " oracle runs in all (points^gains; about 5 minutes)");
  }
  if (!(std::isfinite(kvc_log_offset) && kvc_log_offset >= 0)) {
    throw std::invalid_argument("kvc_log_offset = " + util::number_text(kvc_log_offset) +
                                ": must be finite and >= 0 (0: linear search)");
  }
  if (!(std::isfinite(disagreement_tolerance) && disagreement_tolerance > 0)) {
    throw std::invalid_argument(
        "disagreement_tolerance = " + util::number_text(disagreement_tolerance) +
        ": must be finite and > 0");
  }
  if (!std::isfinite(task.theta_ref_rad)) {
    throw std::invalid_argument("task theta_ref_rad = " + util::number_text(task.theta_ref_rad) +
                                ": must be finite");
  }
  if (!std::isfinite(task.payload_mass_kg)) {
    throw std::invalid_argument(
        "task payload_mass_kg = " + util::number_text(task.payload_mass_kg) + ": must be finite");
  }
  // A zero step has criterion 0 for every gain and no settling band (2 % of 0).
  if (task.theta_ref_rad == 0) {
    throw std::invalid_argument(
        "task theta_ref_rad = 0: must be non-zero (a zero step has criterion 0 for every gain "
        "and no settling band)");
  }
  if (!(std::isfinite(t_final_s) && t_final_s > 0)) {
    throw std::invalid_argument("t_final_s = " + util::number_text(t_final_s) +
                                ": must be finite and > 0");
  }
  if (!(u_max_V > 0)) {
    throw std::invalid_argument("u_max_V = " + util::number_text(u_max_V) +
                                ": must be > 0 (infinity: no actuator limit)");
  }
  arm.validate();
}

namespace {

double first_kvc(const std::vector<std::string>& names, const std::vector<double>& x,
                 const control::Gains& fixed) {
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == "kvc") return x[i];
  }
  return fixed.kvc_V_s_per_m2;
}

// Whether a is a better answer than b: accepted beats not; then lower J, or less violation.
bool better(const MinimizeResult& a, const MinimizeResult& b) {
  if (a.feasible != b.feasible) return a.feasible;
  if (a.feasible) return a.objective < b.objective;
  return a.violation < b.violation;
}

// A custom objective seen through the request's requirements: its requirement values
// picked by name, in request order (it may compute more metrics than are bounded).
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
    Evaluation e = inner_.evaluate(gains);
    if (e.requirement_values.size() != inner_.requirement_names().size()) {
      throw std::logic_error("the custom objective returned " +
                             std::to_string(e.requirement_values.size()) +
                             " requirement values for its " +
                             std::to_string(inner_.requirement_names().size()) + " names");
    }
    std::vector<double> picked;
    for (std::size_t k : pick_) picked.push_back(e.requirement_values[k]);
    e.requirement_values = std::move(picked);
    return e;
  }

 private:
  const Objective& inner_;
  std::vector<std::size_t> pick_;
};

// An oracle evaluation as a search result (violation measured as minimize() does).
MinimizeResult as_result(const std::vector<double>& x, const Evaluation& e,
                         const std::vector<double>& bounds) {
  MinimizeResult r;
  r.x = x;
  r.objective = e.feasible ? e.objective : std::numeric_limits<double>::infinity();
  r.requirement_values = e.requirement_values;
  if (!e.feasible) {
    r.violation = std::numeric_limits<double>::infinity();
    return r;
  }
  for (std::size_t j = 0; j < bounds.size(); ++j) {
    const double b = bounds[j], scale = b != 0 ? std::fabs(b) : 1.0;
    const double v = e.requirement_values[j];
    r.violation += std::isnan(v) ? 1.0 : std::max(0.0, (v - b) / scale);
  }
  r.feasible = r.violation == 0;
  return r;
}

// The surrogate made to agree with the oracle at one point (zeroth-order model
// management): J scaled by J_oracle/J_surrogate there, each requirement value shifted by
// r_oracle − r_surrogate there.
class CorrectedSurrogate final : public Objective {
 public:
  CorrectedSurrogate(const Objective& surrogate, double scale, std::vector<double> shift)
      : Objective(surrogate.gain_names(), surrogate.requirement_names()),
        surrogate_(surrogate),
        scale_(scale),
        shift_(std::move(shift)) {}
  Evaluation evaluate(const double* gains) const override {
    count();
    Evaluation e = surrogate_.evaluate(gains);
    e.objective *= scale_;
    for (std::size_t j = 0; j < shift_.size(); ++j) e.requirement_values[j] += shift_[j];
    return e;
  }

 private:
  const Objective& surrogate_;
  double scale_;
  std::vector<double> shift_;
};

// Up to `steps` corrected-surrogate steps from the oracle's evaluation `at` of best.x:
// each re-optimises the corrected surrogate under the requirements in the local box around
// the last point and evaluates its optimum on the oracle. Stops when a step no longer moves
// (by 1e-4 of the range), the oracle's run there does not settle, or the steps are spent.
// `best` becomes the better of itself and every point evaluated; returns the oracle runs.
template <class LocalBox>
int corrected_steps(const Objective& surrogate, const Objective& oracle,
                    const MinimizeOptions& base, const LocalBox& local_box, Evaluation at,
                    int steps, MinimizeResult& best) {
  std::vector<double> x = best.x;
  int used = 0;
  while (used < steps) {
    const Evaluation predicted = surrogate.evaluate(x.data());
    const bool scalable = std::isfinite(at.objective) && at.objective > 0 &&
                          std::isfinite(predicted.objective) && predicted.objective > 0;
    std::vector<double> shift(at.requirement_values.size(), 0.0);
    for (std::size_t j = 0; j < shift.size(); ++j) {
      const double d = at.requirement_values[j] - predicted.requirement_values[j];
      if (std::isfinite(d)) shift[j] = d;
    }
    const CorrectedSurrogate corrected(surrogate, scalable ? at.objective / predicted.objective : 1,
                                       shift);
    MinimizeOptions m = local_box(x);
    m.optimizer = Optimizer::cobyla;
    m.max_evaluations = 400;
    m.initial_step = 0.1;
    m.x_tolerance = 1e-6;
    const MinimizeResult step = minimize(corrected, m);
    if (!std::isfinite(step.violation)) break;
    double moved = 0;
    for (std::size_t i = 0; i < x.size(); ++i) {
      moved = std::max(moved, std::fabs(search_coordinate(base, i, step.x[i]) -
                                        search_coordinate(base, i, x[i])));
    }
    if (moved < 1e-4) break;
    const Evaluation e = oracle.evaluate(step.x.data());
    ++used;
    MinimizeResult r = as_result(step.x, e, base.requirement_bounds);
    r.termination = "corrected-surrogate step " + std::to_string(used);
    if (better(r, best)) best = r;
    if (!e.feasible) break;
    x = step.x;
    at = e;
  }
  return used;
}

using util::joined;

}  // namespace

TuneSummary tune(const TuneRequest& request) {
  request.validate();
  if (uses_surrogate(request.strategy) && request.model == nullptr) {
    throw std::invalid_argument("strategy '" + std::string(strategy_name(request.strategy)) +
                                "' needs a surrogate model");
  }
  const auto start = std::chrono::steady_clock::now();
  TuneSummary result;
  result.strategy = request.strategy;
  result.gain_names = request.gains;
  result.objective_surrogate = std::numeric_limits<double>::quiet_NaN();

  std::vector<std::string> requirement_names;
  std::vector<double> bounds;
  std::vector<sim::Metric> requirement_metrics;
  for (const auto& r : request.requirements) {
    requirement_names.push_back(r.metric);
    bounds.push_back(r.upper_bound);
    if (request.custom_oracle == nullptr)
      requirement_metrics.push_back(sim::parse_metric(r.metric));
  }
  const bool constrained = !request.requirements.empty();

  // The oracle: the user's own objective, or the simulator of the request's plant.
  std::unique_ptr<OracleObjective> builtin;
  if (request.custom_oracle == nullptr) {
    sim::SimulationOptions so;
    so.t_final_s = request.t_final_s;
    so.max_abs_command_V = request.u_max_V;
    builtin =
        std::make_unique<OracleObjective>(request.arm, request.task, request.gains, request.law, so,
                                          request.objective, requirement_metrics);
  }
  std::unique_ptr<RequirementView> custom;
  if (!builtin)
    custom = std::make_unique<RequirementView>(*request.custom_oracle, requirement_names);
  const Objective& oracle = builtin ? static_cast<const Objective&>(*builtin) : *custom;

  // The network only for the strategies that use it (an oracle run has no domain limit).
  std::unique_ptr<SurrogateObjective> surrogate;
  if (uses_surrogate(request.strategy)) {
    if (builtin) {
      surrogate::ModelUse use;
      use.arm = request.arm;
      use.law = request.law;
      use.t_final_s = request.t_final_s;
      use.max_abs_command_V = request.u_max_V;
      const std::string mismatch =
          surrogate::check_model_use(*request.model, use, request.allow_model_mismatch);
      if (!mismatch.empty()) result.notes.push_back(mismatch);
    }
    surrogate = std::make_unique<SurrogateObjective>(
        *request.model, request.task, request.gains,
        builtin ? request.objective : std::vector<ObjectiveTerm>{{sim::Metric::criterion, 1.0}},
        requirement_names);
    surrogate->require_bounds_in_domain(request.lower, request.upper);
  }

  const Budgets budgets = resolve_budgets(request);
  MinimizeOptions base;
  base.lower = request.lower;
  base.upper = request.upper;
  base.x_tolerance = request.x_tolerance;
  base.requirement_bounds = bounds;
  base.violation_penalty = request.violation_penalty;
  base.log_offset.assign(request.gains.size(), 0.0);
  for (std::size_t i = 0; i < request.gains.size(); ++i) {
    if (request.gains[i] == "kvc") base.log_offset[i] = request.kvc_log_offset;
  }
  // The local method of every default: BOBYQA models the objective best, but knows no
  // constraints; with requirements, COBYLA takes them as constraints.
  const Optimizer local_method = constrained ? Optimizer::cobyla : Optimizer::bobyqa;

  MinimizeOptions sweep_options = base;
  sweep_options.optimizer = Optimizer::grid;
  sweep_options.log_offset.clear();  // the chapter's linear grid
  sweep_options.max_evaluations = request.sweep_points;
  // The `oracle` strategy (and the fallback to it). The default: DIRECT-L on the budget
  // less the polish, then the local method from its best point in a box of ± one DIRECT
  // cell (a third of the box per division, so ±3 % of the coordinate's range) — DIRECT
  // finds the basin quickly but converges slowly inside it.
  auto run_oracle = [&](std::optional<Optimizer> optimizer) {
    MinimizeOptions o = base;
    o.optimizer = optimizer.value_or(Optimizer::direct_l);
    const int polish = optimizer ? 0 : budgets.oracle_polish_budget;
    o.max_evaluations = budgets.oracle_budget - polish;
    MinimizeResult global = minimize(oracle, o);
    if (polish == 0 || global.x.empty() || !std::isfinite(global.violation)) return global;
    MinimizeOptions p = base;
    p.optimizer = local_method;
    p.max_evaluations = polish;
    p.start = global.x;
    MinimizeResult local = minimize(oracle, p);
    const long evaluations = local.evaluations + global.evaluations;
    const std::string termination = global.termination + "; then " + local.termination;
    MinimizeResult& kept = better(local, global) ? local : global;
    kept.evaluations = evaluations;
    kept.termination = termination;
    return kept;
  };
  const std::string oracle_name =
      request.optimizer                  ? std::string(optimizer_name(*request.optimizer))
      : budgets.oracle_polish_budget > 0 ? "direct-l+" + std::string(optimizer_name(local_method))
                                         : "direct-l";

  MinimizeResult best;
  if (request.strategy == Strategy::sweep) {
    result.optimizer = "grid";
    best = minimize(oracle, sweep_options);
  } else if (request.strategy == Strategy::oracle) {
    result.optimizer = oracle_name;
    best = run_oracle(request.optimizer);
  } else {
    // Global search on the surrogate, then a local polish from its best point: L-BFGS on
    // the network's gradient, or COBYLA with the requirements as constraints.
    MinimizeOptions o = base;
    o.optimizer = request.optimizer.value_or(Optimizer::direct_l);
    // A grid has sweep_points per gain in every strategy, as the option says.
    o.max_evaluations =
        o.optimizer == Optimizer::grid ? request.sweep_points : budgets.surrogate_budget;
    MinimizeResult proposal = minimize(*surrogate, o);
    result.optimizer = std::string(optimizer_name(o.optimizer));
    if (!request.optimizer && std::isfinite(proposal.violation)) {
      MinimizeOptions polish = base;
      polish.optimizer = constrained ? Optimizer::cobyla : Optimizer::lbfgs;
      polish.start = proposal.x;
      polish.max_evaluations = constrained ? 400 : 50;
      polish.initial_step = 0.02;
      polish.x_tolerance = std::min(base.x_tolerance, 1e-6);
      const MinimizeResult polished = minimize(*surrogate, polish);
      if (better(polished, proposal) ||
          (polished.feasible == proposal.feasible && polished.objective == proposal.objective)) {
        proposal = polished;
      }
      result.optimizer += "+" + std::string(optimizer_name(polish.optimizer));
    }
    result.termination = proposal.termination;
    best = proposal;
    if (request.strategy == Strategy::surrogate_then_oracle) {
      const Evaluation check = oracle.evaluate(proposal.x.data());
      const double disagreement = std::fabs(check.objective - proposal.objective) / check.objective;
      if (!std::isfinite(proposal.violation) || !check.feasible ||
          !(disagreement <= request.disagreement_tolerance)) {
        result.notes.push_back(
            !std::isfinite(proposal.violation)
                ? "the surrogate found no stable gain; fell back to the oracle"
            : !check.feasible
                ? std::string(check.stable() ? "the surrogate's proposal does not settle on the "
                                             : "the surrogate's proposal is unstable on the ") +
                      "oracle (" + check.reason + "); fell back to the oracle"
                : "the surrogate disagrees with the oracle by " +
                      std::to_string(100 * disagreement) + " %; fell back to the oracle");
        best = run_oracle(std::nullopt);
        result.optimizer += " -> oracle " + oracle_name;
      } else {
        // Local refinement on the oracle in a box of ±10 % of the range, under the same
        // requirements as constraints: corrected-surrogate steps first (with requirements),
        // then the local method on the oracle with what is left of the budget.
        const auto local_box = [&](const std::vector<double>& centre) {
          MinimizeOptions box = base;
          for (std::size_t i = 0; i < request.gains.size(); ++i) {
            const double half = 0.1 * (request.upper[i] - request.lower[i]);
            box.lower[i] = std::max(request.lower[i], centre[i] - half);
            box.upper[i] = std::min(request.upper[i], centre[i] + half);
            if (!(box.lower[i] < box.upper[i])) box.upper[i] = box.lower[i] + 1e-9 * half;
          }
          box.start = centre;
          return box;
        };
        MinimizeResult checked = as_result(proposal.x, check, bounds);
        checked.termination = "the surrogate's proposal";
        MinimizeResult refined = checked;
        int used = 0;
        if (constrained) {
          used = corrected_steps(*surrogate, oracle, base, local_box, check,
                                 std::min(request.corrections, budgets.refine_budget), refined);
          if (used > 0) result.optimizer += " + " + std::to_string(used) + " corrected steps";
        }
        // The local method in rounds: when a round ends on its box's edge (not the
        // request's bound), the optimum lies beyond it and the next round is centred there;
        // otherwise the next round goes on in the same box from the best point.
        int left = budgets.refine_budget - used;
        const int dimension = static_cast<int>(request.gains.size());
        MinimizeOptions refine = local_box(refined.x);
        refine.optimizer = local_method;
        while (left >= 2) {
          refine.start = refined.x;
          refine.max_evaluations = left >= 4 * (dimension + 1) ? left / 2 : left;
          MinimizeResult local = minimize(oracle, refine);
          left -= static_cast<int>(local.evaluations);
          local.termination = "oracle refinement: " + local.termination;
          if (better(local, refined)) refined = local;
          bool on_edge = false;
          for (std::size_t i = 0; i < request.gains.size(); ++i) {
            const double c = search_coordinate(refine, i, refined.x[i]);
            on_edge = on_edge || (c <= 1e-3 && refine.lower[i] > request.lower[i]) ||
                      (c >= 1 - 1e-3 && refine.upper[i] < request.upper[i]);
          }
          if (on_edge) {
            refine = local_box(refined.x);
            refine.optimizer = local_method;
          }
        }
        result.optimizer += " + oracle " + std::string(optimizer_name(local_method));
        best = refined;
        if (!best.feasible) {
          result.notes.push_back(
              "no design near the surrogate's proposal meets every requirement on the oracle; "
              "fell back to the oracle");
          MinimizeResult fallback = run_oracle(std::nullopt);
          if (better(fallback, best)) best = fallback;
          result.optimizer += " -> oracle " + oracle_name;
        }
      }
    }
  }
  if (result.termination.empty() || request.strategy != Strategy::surrogate) {
    result.termination = best.termination;
  }

  // Verify: every reported oracle value comes from the oracle at the reported gains — the
  // search's own run where the oracle searched (the same run, bit for bit), one more run for
  // the `surrogate` strategy.
  result.gains = best.x;
  result.kvc = first_kvc(request.gains, best.x, request.task.gains);
  Evaluation verified;
  if (request.strategy == Strategy::surrogate) {
    verified = oracle.evaluate(best.x.data());
    if (!verified.feasible)
      result.notes.push_back("verification on the oracle: " + verified.reason);
  } else {
    verified.objective = best.objective;
    verified.requirement_values = best.requirement_values;
    verified.feasible = std::isfinite(best.violation);  // a settled point was found
    verified.unsettled = false;
    if (!verified.feasible) {
      // No settled point: tell stable from unstable at the point shown.
      const Evaluation e = oracle.evaluate(best.x.data());
      verified = e;
    }
  }
  result.objective_oracle = verified.objective;
  result.settled = verified.feasible;
  result.stable = verified.stable();
  std::vector<double> predicted;
  if (surrogate) {
    const Evaluation p = surrogate->evaluate(best.x.data());
    result.objective_surrogate = p.objective;
    predicted = p.requirement_values;
  }
  std::vector<std::string> violated;
  for (std::size_t j = 0; j < request.requirements.size(); ++j) {
    RequirementCheck c;
    c.metric = request.requirements[j].metric;
    c.upper_bound = request.requirements[j].upper_bound;
    c.oracle = j < verified.requirement_values.size() ? verified.requirement_values[j]
                                                      : std::numeric_limits<double>::quiet_NaN();
    c.surrogate = j < predicted.size() ? predicted[j] : std::numeric_limits<double>::quiet_NaN();
    c.margin = c.upper_bound - c.oracle;
    c.holds = c.oracle <= c.upper_bound;
    if (!c.holds) violated.push_back(c.metric);
    result.requirements.push_back(c);
  }
  result.feasible = result.settled && violated.empty() && std::isfinite(result.objective_oracle);
  if (result.settled && !std::isfinite(result.objective_oracle)) {
    result.notes.push_back("the objective is not finite at the answer: not a feasible design");
  }
  if (!result.settled) {
    result.notes.push_back("no settled gain in bounds");
  } else if (!violated.empty()) {
    result.notes.push_back(
        "no design found in bounds meets every requirement; this is the "
        "least-violating one (violated: " +
        joined(violated) + ")");
  }
  if (result.settled) {
    for (std::size_t i = 0; i < request.gains.size(); ++i) {
      // 1 % of the range of the coordinate searched (the log coordinate for Kvc: Kvc 2e5
      // in [0, 1e8] is well inside, not "near 0").
      const MinimizeOptions& o = request.strategy == Strategy::sweep ? sweep_options : base;
      const double s = search_coordinate(o, i, best.x[i]);
      const bool low = s <= 0.01, high = s >= 0.99;
      if (!low && !high) continue;
      result.at_bound.push_back(request.gains[i]);
      std::ostringstream out;
      out.precision(6);
      out << request.gains[i] << " = " << best.x[i] << " is within 1 % of its "
          << (high ? "upper" : "lower") << " bound "
          << util::number_text(high ? request.upper[i] : request.lower[i])
          << ": the optimum may lie beyond it";
      result.notes.push_back(out.str());
    }
  }
  // Every metric at the answer, for the report (one more run of the built-in oracle).
  if (builtin) {
    const sim::SimulationResult all = builtin->simulate_all_metrics(best.x.data());
    for (sim::Metric m : sim::all_metrics()) {
      // A requirement's metric is shown as the run that decided it had it: the extra
      // quadratures of this run change the integrator's steps and so the last digits.
      double value = sim::metric_value(all.criteria, m);
      for (std::size_t j = 0; j < result.requirements.size(); ++j) {
        if (result.requirements[j].metric == sim::metric_name(m))
          value = result.requirements[j].oracle;
      }
      result.metrics.emplace_back(std::string(sim::metric_name(m)), value);
    }
  }
  result.oracle_evaluations = oracle.evaluations();
  result.surrogate_evaluations = surrogate ? surrogate->evaluations() : 0;
  result.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace flextune::tune
