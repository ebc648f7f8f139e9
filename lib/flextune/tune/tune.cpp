#include <flextune/tune/tune.hpp>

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
    if (!std::isfinite(lower[i]) || !std::isfinite(upper[i]) || !(lower[i] < upper[i])) {
      std::ostringstream out;
      out << "invalid bounds for " << gains[i] << ": [" << lower[i] << ", " << upper[i]
          << "] (must be finite with min < max)";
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
  if (surrogate_budget < 1 || oracle_budget < 1 || refine_budget < 1 || sweep_points < 2) {
    throw std::invalid_argument("budgets must be >= 1 and sweep points >= 2");
  }
  if (!std::isfinite(task.theta_ref_rad) || !std::isfinite(task.payload_mass_kg)) {
    throw std::invalid_argument("task must be finite");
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
    surrogate = std::make_unique<SurrogateObjective>(*request.model, request.task, request.gains);
    surrogate->require_bounds_in_domain(request.lower, request.upper);
  }

  MinimizeOptions base;
  base.lower = request.lower;
  base.upper = request.upper;
  base.x_tolerance = request.x_tolerance;

  auto run_oracle = [&](const std::string& optimizer) {
    MinimizeOptions o = base;
    o.optimizer = optimizer;
    o.max_evaluations = optimizer == "grid" ? request.sweep_points : request.oracle_budget;
    return minimize(oracle, o);
  };

  MinimizeResult best;
  if (request.strategy == "sweep") {
    result.optimizer = "grid";
    best = run_oracle("grid");
  } else if (request.strategy == "oracle") {
    result.optimizer = request.optimizer.empty() ? "direct-l" : request.optimizer;
    best = run_oracle(result.optimizer);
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
        best = run_oracle("direct-l");
        result.optimizer += " -> oracle direct-l";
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
    result.stable = check.feasible;
    if (!check.feasible)
      result.notes.push_back("verification: unstable on the oracle (" + check.reason + ")");
  } else {
    result.criterion_oracle = best.criterion;
    result.stable = best.feasible;
  }
  result.found = best.feasible && result.stable;
  if (!best.feasible) result.notes.push_back("no stable gain in bounds");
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
    out << "no stable gain in bounds (" << strategy << ", " << optimizer << ")\n";
  } else {
    for (std::size_t i = 0; i < gains.size(); ++i)
      out << gain_names[i] << " = " << gains[i] << "\n";
    out << "criterion on the oracle " << criterion_oracle;
    if (std::isfinite(criterion_surrogate)) out << ", on the surrogate " << criterion_surrogate;
    out << (stable ? ", stable\n" : ", UNSTABLE\n");
  }
  out << "cost: " << oracle_evaluations << " oracle and " << surrogate_evaluations
      << " surrogate evaluations, " << wall_time_s << " s (" << strategy << ", " << optimizer
      << ")\n";
  out << "termination: " << termination << "\n";
  for (const auto& n : notes) out << "note: " << n << "\n";
  return out.str();
}

}  // namespace flextune::tune
