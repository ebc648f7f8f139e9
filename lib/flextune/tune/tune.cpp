#include <flextune/surrogate/model_use.hpp>
#include <flextune/tune/tune.hpp>
#include <flextune/util/number_text.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace flextune::tune {

std::vector<std::string> strategy_names() {
  return {"surrogate", "surrogate-then-oracle", "oracle", "sweep"};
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

void TuneRequest::validate() const {
  const auto strategies = strategy_names();
  if (std::find(strategies.begin(), strategies.end(), strategy) == strategies.end()) {
    throw std::invalid_argument("unknown strategy '" + strategy +
                                "' (expected surrogate, surrogate-then-oracle, oracle or sweep)");
  }
  if (gains.empty()) throw std::invalid_argument("no gain to tune");
  control::Gains probe;
  for (const auto& g : gains) set_gain(probe, g, 0.0);  // rejects unknown names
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
  if (!optimizer.empty()) {
    const auto names = optimizer_names();
    if (std::find(names.begin(), names.end(), optimizer) == names.end()) {
      throw std::invalid_argument("unknown optimizer '" + optimizer +
                                  "' (expected direct-l, crs2, mlsl, bobyqa, cobyla, lbfgs, "
                                  "ceres or grid)");
    }
  }
  require_budget("surrogate_budget", surrogate_budget, 1, kMaxSurrogateBudget,
                 "about a second of network evaluations");
  require_budget("oracle_budget", oracle_budget, 1, kMaxOracleBudget, "about 3 s of oracle runs");
  require_budget("oracle_polish_budget", oracle_polish_budget, 0, oracle_budget - 1,
                 "the polish is part of oracle_budget and leaves the global search one or more");
  require_budget("refine_budget", refine_budget, 1, kMaxOracleBudget, "about 3 s of oracle runs");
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

}  // namespace

TuneResult tune(const TuneRequest& request) {
  request.validate();
  if ((request.strategy == "surrogate" || request.strategy == "surrogate-then-oracle") &&
      request.model == nullptr) {
    throw std::invalid_argument("strategy '" + request.strategy + "' needs a surrogate model");
  }
  const auto start = std::chrono::steady_clock::now();
  TuneResult result;
  result.strategy = request.strategy;
  result.gain_names = request.gains;
  result.criterion_surrogate = std::numeric_limits<double>::quiet_NaN();

  const OracleObjective oracle(request.arm, request.task, request.gains);
  // The network only for the strategies that use it (an oracle run has no domain limit).
  std::unique_ptr<SurrogateObjective> surrogate;
  if (request.strategy == "surrogate" || request.strategy == "surrogate-then-oracle") {
    // The oracle above runs law mpid with the default horizon and integrator: the model
    // must have been made for those and this plant.
    surrogate::ModelUse use;
    use.arm = request.arm;
    const std::string mismatch =
        surrogate::check_model_use(*request.model, use, request.allow_model_mismatch);
    if (!mismatch.empty()) result.notes.push_back(mismatch);
    surrogate = std::make_unique<SurrogateObjective>(*request.model, request.task, request.gains);
    surrogate->require_bounds_in_domain(request.lower, request.upper);
  }

  MinimizeOptions base;
  base.lower = request.lower;
  base.upper = request.upper;
  base.x_tolerance = request.x_tolerance;
  base.log_offset.assign(request.gains.size(), 0.0);
  for (std::size_t i = 0; i < request.gains.size(); ++i) {
    if (request.gains[i] == "kvc") base.log_offset[i] = request.kvc_log_offset;
  }

  MinimizeOptions sweep_options = base;
  sweep_options.optimizer = "grid";
  sweep_options.log_offset.clear();  // the chapter's linear grid
  sweep_options.max_evaluations = request.sweep_points;
  auto run_sweep = [&] { return minimize(oracle, sweep_options); };
  // The `oracle` strategy (and the fallback to it). The default: DIRECT-L on the budget
  // less the polish, then BOBYQA from its best point in a box of ± one DIRECT cell
  // (a third of the box per division, so ±3 % of the coordinate's range) — DIRECT finds
  // the basin quickly but converges slowly inside it.
  auto run_oracle = [&](const std::string& optimizer) {
    MinimizeOptions o = base;
    o.optimizer = optimizer.empty() ? "direct-l" : optimizer;
    const int polish = optimizer.empty() ? request.oracle_polish_budget : 0;
    o.max_evaluations = request.oracle_budget - polish;
    MinimizeResult global = minimize(oracle, o);
    if (polish == 0 || !global.feasible) return global;
    MinimizeOptions p = base;
    p.optimizer = "bobyqa";
    p.max_evaluations = polish;
    p.start = global.x;
    MinimizeResult local = minimize(oracle, p);
    local.evaluations += global.evaluations;
    local.termination = global.termination + "; then " + local.termination;
    if (!(local.feasible && local.criterion < global.criterion)) {
      global.evaluations = local.evaluations;
      global.termination = local.termination;
      return global;
    }
    return local;
  };
  const std::string oracle_name =
      request.optimizer.empty()
          ? (request.oracle_polish_budget > 0 ? "direct-l+bobyqa" : "direct-l")
          : request.optimizer;

  MinimizeResult best;
  if (request.strategy == "sweep") {
    result.optimizer = "grid";
    best = run_sweep();
  } else if (request.strategy == "oracle") {
    result.optimizer = oracle_name;
    best = run_oracle(request.optimizer);
  } else {
    // Global search on the surrogate, then a gradient polish from its best point.
    MinimizeOptions o = base;
    o.optimizer = request.optimizer.empty() ? "direct-l" : request.optimizer;
    // A grid has sweep_points per gain in every strategy, as the option says.
    o.max_evaluations = o.optimizer == "grid" ? request.sweep_points : request.surrogate_budget;
    MinimizeResult proposal = minimize(*surrogate, o);
    result.optimizer = o.optimizer;
    if (request.optimizer.empty() && proposal.feasible) {
      MinimizeOptions polish = base;
      polish.optimizer = "lbfgs";
      polish.start = proposal.x;
      polish.max_evaluations = 50;
      polish.x_tolerance = std::min(base.x_tolerance, 1e-6);
      const MinimizeResult polished = minimize(*surrogate, polish);
      if (polished.feasible && polished.criterion <= proposal.criterion) proposal = polished;
      result.optimizer = "direct-l+lbfgs";
    }
    result.termination = proposal.termination;
    best = proposal;
    if (request.strategy == "surrogate-then-oracle") {
      const Evaluation check = oracle.evaluate(proposal.x.data());
      const double disagreement = std::fabs(check.criterion - proposal.criterion) / check.criterion;
      if (!proposal.feasible || !check.feasible ||
          !(disagreement <= request.disagreement_tolerance)) {
        result.notes.push_back(
            !proposal.feasible ? "the surrogate found no stable gain; fell back to the oracle"
            : !check.feasible
                ? "the surrogate's proposal is unstable on the oracle (" + check.reason +
                      "); fell back to the oracle"
                : "the surrogate disagrees with the oracle by " +
                      std::to_string(100 * disagreement) + " %; fell back to the oracle");
        best = run_oracle("");
        result.optimizer += " -> oracle " + oracle_name;
      } else {
        // Local refinement on the oracle in a box of ±10 % of the range.
        MinimizeOptions refine = base;
        refine.optimizer = "bobyqa";
        refine.max_evaluations = request.refine_budget;
        refine.start = proposal.x;
        for (std::size_t i = 0; i < request.gains.size(); ++i) {
          const double half = 0.1 * (request.upper[i] - request.lower[i]);
          refine.lower[i] = std::max(request.lower[i], proposal.x[i] - half);
          refine.upper[i] = std::min(request.upper[i], proposal.x[i] + half);
          if (!(refine.lower[i] < refine.upper[i])) refine.upper[i] = refine.lower[i] + 1e-9 * half;
        }
        MinimizeResult refined = minimize(oracle, refine);
        best = refined.feasible && refined.criterion <= check.criterion
                   ? refined
                   : MinimizeResult{proposal.x, check.criterion, true, refined.termination, 0};
        result.optimizer += " + oracle bobyqa";
      }
    }
  }
  if (result.termination.empty() || request.strategy != "surrogate") {
    result.termination = best.termination;
  }

  // Verify: every reported criterion_oracle comes from the simulator at the reported gain.
  result.gains = best.x;
  result.kvc = first_kvc(request.gains, best.x, request.task.gains);
  if (request.strategy == "surrogate") {
    const Evaluation check = oracle.evaluate(best.x.data());
    result.criterion_oracle = check.criterion;
    result.stable = check.stable();
    result.settled = check.feasible;
    if (!check.feasible) result.notes.push_back("verification on the oracle: " + check.reason);
  } else {
    // Every point the oracle searches accept is settled (hence stable).
    result.criterion_oracle = best.criterion;
    result.stable = result.settled = best.feasible;
  }
  result.found = best.feasible && result.settled;
  if (!best.feasible) result.notes.push_back("no settled gain in bounds");
  if (result.found) {
    for (std::size_t i = 0; i < request.gains.size(); ++i) {
      // 1 % of the range of the coordinate searched (the log coordinate for Kvc: Kvc 2e5
      // in [0, 1e8] is well inside, not "near 0").
      const MinimizeOptions& o = request.strategy == "sweep" ? sweep_options : base;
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
  if (surrogate) result.criterion_surrogate = surrogate->evaluate(best.x.data()).criterion;
  result.oracle_evaluations = oracle.evaluations();
  result.surrogate_evaluations = surrogate ? surrogate->evaluations() : 0;
  result.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

std::string TuneResult::report() const {
  std::ostringstream out;
  out.precision(6);
  if (!found) {
    out << "no settled gain in bounds (" << strategy << ", " << optimizer << ")\n";
  } else {
    for (std::size_t i = 0; i < gains.size(); ++i)
      out << gain_names[i] << " = " << gains[i] << "\n";
    out << "criterion on the oracle " << criterion_oracle;
    if (std::isfinite(criterion_surrogate)) out << ", on the surrogate " << criterion_surrogate;
    out << (settled  ? ", stable and settled\n"
            : stable ? ", stable but NOT SETTLED\n"
                     : ", UNSTABLE\n");
  }
  out << "cost: " << oracle_evaluations << " oracle and " << surrogate_evaluations
      << " surrogate evaluations, " << wall_time_s << " s (" << strategy << ", " << optimizer
      << ")\n";
  out << "termination: " << termination << "\n";
  for (const auto& n : notes) out << "note: " << n << "\n";
  return out.str();
}

}  // namespace flextune::tune
