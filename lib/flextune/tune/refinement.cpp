#include <flextune/tune/refinement.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace flextune::tune {

MinimizeResult as_result(const std::vector<double>& x, const Evaluation& e,
                         const std::vector<double>& bounds) {
  MinimizeResult r;
  r.x = x;
  r.objective = e.feasible ? e.objective : std::numeric_limits<double>::infinity();
  r.requirement_values = e.requirement_values;
  r.evaluations = 1;
  if (!e.feasible) {
    r.violation = std::numeric_limits<double>::infinity();
    return r;
  }
  r.violation = requirement_violation(e.requirement_values, bounds);
  r.feasible = r.violation == 0;
  return r;
}

MinimizeOptions base_search_options(const TuneRequest& request) {
  MinimizeOptions o;
  o.lower = request.lower;
  o.upper = request.upper;
  o.x_tolerance = request.x_tolerance;
  for (const Requirement& r : request.requirements) o.requirement_bounds.push_back(r.upper_bound);
  o.violation_penalty = request.violation_penalty;
  o.log_offset.assign(request.gains.size(), 0.0);
  for (std::size_t i = 0; i < request.gains.size(); ++i) {
    if (request.gains[i] == "kvc") o.log_offset[i] = request.kvc_log_offset;
  }
  return o;
}

namespace {

// The box of ±half_width of each gain's range around centre, inside the request's bounds.
MinimizeOptions local_box(const RefinementSetting& setting, const std::vector<double>& centre) {
  const MinimizeOptions& base = setting.base;
  MinimizeOptions box = base;
  for (std::size_t i = 0; i < centre.size(); ++i) {
    const double half = setting.half_width * (base.upper[i] - base.lower[i]);
    box.lower[i] = std::max(base.lower[i], centre[i] - half);
    box.upper[i] = std::min(base.upper[i], centre[i] + half);
    if (!(box.lower[i] < box.upper[i])) box.upper[i] = box.lower[i] + 1e-9 * half;
  }
  box.start = centre;
  box.optimizer = setting.local_method;
  return box;
}

// Up to `steps` corrected-surrogate steps from best (evaluated on the oracle as `at`).
// Stops when a step no longer moves (by 1e-4 of the range), the oracle's run there does
// not settle, the corrected surrogate has no stable point, or the steps are spent. `best`
// becomes the better of itself and every point evaluated.
StageReport corrected_steps(const Objective& surrogate, const Objective& oracle,
                            const RefinementSetting& setting, Evaluation at, int steps,
                            MinimizeResult& best) {
  StageReport report;
  report.stage = Stage::corrected_steps;
  report.evaluator = Evaluator::oracle;
  report.optimizer = Optimizer::cobyla;
  report.termination = Termination::budget;
  std::vector<double> x = best.x;
  while (report.evaluations < steps) {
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
    MinimizeOptions m = local_box(setting, x);
    m.optimizer = Optimizer::cobyla;
    m.max_evaluations = 400;
    m.initial_step = 0.1;
    m.x_tolerance = 1e-6;
    const MinimizeResult step = minimize(corrected, m);
    if (!std::isfinite(step.violation)) {
      report.termination = Termination::failure;
      break;
    }
    double moved = 0;
    for (std::size_t i = 0; i < x.size(); ++i) {
      moved = std::max(moved, std::fabs(search_coordinate(setting.base, i, step.x[i]) -
                                        search_coordinate(setting.base, i, x[i])));
    }
    if (moved < 1e-4) {
      report.termination = Termination::x_tolerance;
      break;
    }
    const Evaluation e = oracle.evaluate(step.x.data());
    ++report.evaluations;
    const MinimizeResult r = as_result(step.x, e, setting.base.requirement_bounds);
    if (better_result(r, best)) best = r;
    if (!e.feasible) {
      report.termination = Termination::unsettled_step;
      break;
    }
    x = step.x;
    at = e;
  }
  return report;
}

}  // namespace

MinimizeResult refine_on_oracle(const Objective& surrogate, const Objective& oracle,
                                const RefinementSetting& setting, const MinimizeResult& start,
                                const Evaluation& at_start, std::vector<StageReport>& stages) {
  MinimizeResult refined = start;
  int left = setting.budget;
  if (!setting.base.requirement_bounds.empty()) {
    const StageReport steps =
        corrected_steps(surrogate, oracle, setting, at_start,
                        std::min(setting.corrections, setting.budget), refined);
    left -= static_cast<int>(steps.evaluations);
    stages.push_back(steps);
  }
  const std::size_t n = start.x.size();
  const int dimension = static_cast<int>(n);
  MinimizeOptions refine = local_box(setting, refined.x);
  while (left >= 2) {
    refine.start = refined.x;
    refine.max_evaluations = left >= 4 * (dimension + 1) ? left / 2 : left;
    const MinimizeResult local = minimize(oracle, refine);
    left -= static_cast<int>(local.evaluations);
    stages.push_back({Stage::refinement, Evaluator::oracle, refine.optimizer, local.evaluations,
                      local.termination});
    if (better_result(local, refined)) refined = local;
    bool on_edge = false;
    for (std::size_t i = 0; i < n; ++i) {
      const double c = search_coordinate(refine, i, refined.x[i]);
      on_edge = on_edge || (c <= 1e-3 && refine.lower[i] > setting.base.lower[i]) ||
                (c >= 1 - 1e-3 && refine.upper[i] < setting.base.upper[i]);
    }
    if (on_edge) refine = local_box(setting, refined.x);
  }
  return refined;
}

}  // namespace flextune::tune
