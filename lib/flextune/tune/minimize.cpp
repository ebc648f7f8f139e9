#include <flextune/tune/minimize.hpp>

#include <ceres/gradient_problem.h>
#include <ceres/gradient_problem_solver.h>
#include <nlopt.hpp>

#include <flextune/util/number_text.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace flextune::tune {

std::vector<std::string> optimizer_names() {
  return {"direct-l", "crs2", "mlsl", "bobyqa", "cobyla", "lbfgs", "ceres", "grid"};
}

bool optimizer_needs_gradient(const std::string& name) {
  return name == "lbfgs" || name == "ceres";
}

void MinimizeOptions::validate(std::size_t dimension) const {
  const auto names = optimizer_names();
  if (std::find(names.begin(), names.end(), optimizer) == names.end()) {
    throw std::invalid_argument("unknown optimizer '" + optimizer +
                                "' (expected direct-l, crs2, mlsl, bobyqa, cobyla, lbfgs, ceres "
                                "or grid)");
  }
  if (lower.size() != dimension || upper.size() != dimension) {
    throw std::invalid_argument("bounds must have one entry per tuned gain");
  }
  for (std::size_t i = 0; i < dimension; ++i) {
    if (!std::isfinite(lower[i]) || !std::isfinite(upper[i]) || !(lower[i] < upper[i])) {
      std::ostringstream out;
      out << "invalid bounds [" << lower[i] << ", " << upper[i]
          << "]: must be finite with lower < upper";
      throw std::invalid_argument(out.str());
    }
  }
  if (!start.empty()) {
    if (start.size() != dimension)
      throw std::invalid_argument("start must have one entry per gain");
    for (std::size_t i = 0; i < dimension; ++i) {
      if (!(start[i] >= lower[i] && start[i] <= upper[i])) {
        throw std::invalid_argument("start point outside the bounds");
      }
    }
  }
  if (!log_offset.empty()) {
    if (log_offset.size() != dimension)
      throw std::invalid_argument("log_offset must have one entry per gain (or none)");
    for (std::size_t i = 0; i < dimension; ++i) {
      if (!(std::isfinite(log_offset[i]) && log_offset[i] >= 0)) {
        throw std::invalid_argument("log_offset = " + util::number_text(log_offset[i]) +
                                    ": must be finite and >= 0");
      }
    }
  }
  if (max_evaluations < 1) {
    throw std::invalid_argument("max_evaluations = " + std::to_string(max_evaluations) +
                                ": must be >= 1");
  }
  if (!(x_tolerance > 0 && x_tolerance < 1)) {
    throw std::invalid_argument("x_tolerance must be in (0, 1)");
  }
}

namespace {

constexpr double kInfeasibleMargin = 5.0;

// Works in s ∈ [0, 1]ⁿ (each gain scaled by its range, or its log coordinate by that
// coordinate's range), on f = log C with the penalty.
class Search {
 public:
  Search(const Objective& objective, const MinimizeOptions& options)
      : objective_(objective), options_(options), n_(objective.dimension()), log_span_(n_, 0.0) {
    for (std::size_t i = 0; i < n_ && !options.log_offset.empty(); ++i) {
      const double c = options.log_offset[i];
      if (c > 0) log_span_[i] = std::log1p((options.upper[i] - options.lower[i]) / c);
    }
  }

  double gain_of(std::size_t i, double s) const {
    const double si = std::clamp(s, 0.0, 1.0);
    const double lo = options_.lower[i], hi = options_.upper[i];
    if (log_span_[i] > 0) {
      // g − lower + c = c·e^(s·span): s = 0 and 1 give the bounds (clamped against rounding).
      return std::min(hi, lo + options_.log_offset[i] * std::expm1(si * log_span_[i]));
    }
    // At s = 1 the sum can round one ulp above upper; the network's domain check is exact
    // and a bound equal to the domain's edge is allowed, so cap it.
    return std::min(hi, lo + si * (hi - lo));
  }
  double coordinate_of(std::size_t i, double g) const {
    const double lo = options_.lower[i], hi = options_.upper[i];
    if (log_span_[i] > 0) return std::log1p((g - lo) / options_.log_offset[i]) / log_span_[i];
    return (g - lo) / (hi - lo);
  }
  /// dg/ds.
  double slope(std::size_t i, double g) const {
    if (log_span_[i] > 0) return (g - options_.lower[i] + options_.log_offset[i]) * log_span_[i];
    return options_.upper[i] - options_.lower[i];
  }

  std::vector<double> to_gains(const double* s) const {
    std::vector<double> g(n_);
    for (std::size_t i = 0; i < n_; ++i) g[i] = gain_of(i, s[i]);
    return g;
  }

  // f(s) and, when grad != nullptr, ∂f/∂s.
  double f(const double* s, double* grad) {
    const std::vector<double> g = to_gains(s);
    Evaluation e;
    std::vector<double> dC(n_, 0.0);
    if (grad != nullptr) {
      e = objective_.evaluate_with_gradient(g.data(), dC.data());
    } else {
      e = objective_.evaluate(g.data());
    }
    ++evaluations_;
    const bool finite = std::isfinite(e.criterion) && e.criterion > 0;
    double value;
    if (e.feasible && finite) {
      value = std::log(e.criterion);
      worst_feasible_ = std::max(worst_feasible_, value);
      if (value < best_value_) {
        best_value_ = value;
        best_ = g;
        best_criterion_ = e.criterion;
      }
    } else {
      const double base = std::isfinite(worst_feasible_) ? worst_feasible_ : 0.0;
      value = (finite ? std::max(std::log(e.criterion), base) : base) + kInfeasibleMargin;
      if (best_.empty() && !any_point_) fallback_ = g;
      any_point_ = true;
    }
    if (grad != nullptr) {
      for (std::size_t i = 0; i < n_; ++i) {
        grad[i] = finite ? dC[i] / e.criterion * slope(i, g[i]) : 0.0;
      }
    }
    return value;
  }

  MinimizeResult result(std::string termination) const {
    MinimizeResult r;
    r.termination = std::move(termination);
    r.evaluations = evaluations_;
    if (!best_.empty()) {
      r.x = best_;
      r.criterion = best_criterion_;
      r.feasible = true;
    } else {
      r.x = fallback_.empty() ? to_gains(std::vector<double>(n_, 0.5).data()) : fallback_;
      r.criterion = std::numeric_limits<double>::infinity();
      r.feasible = false;
    }
    return r;
  }

  std::size_t dimension() const { return n_; }
  const MinimizeOptions& options() const { return options_; }
  std::vector<double> start() const {
    std::vector<double> s(n_, 0.5);
    for (std::size_t i = 0; i < n_ && !options_.start.empty(); ++i) {
      s[i] = std::clamp(coordinate_of(i, options_.start[i]), 0.0, 1.0);
    }
    return s;
  }

 private:
  const Objective& objective_;
  const MinimizeOptions& options_;
  std::size_t n_;
  std::vector<double> log_span_;  ///< log(1 + range/offset) per gain; 0: linear
  long evaluations_ = 0;
  double best_value_ = std::numeric_limits<double>::infinity();
  double worst_feasible_ = -std::numeric_limits<double>::infinity();
  double best_criterion_ = std::numeric_limits<double>::infinity();
  std::vector<double> best_, fallback_;
  bool any_point_ = false;
};

std::string nlopt_result_name(nlopt::result r) {
  switch (r) {
    case nlopt::SUCCESS:
      return "success";
    case nlopt::STOPVAL_REACHED:
      return "stopval reached";
    case nlopt::FTOL_REACHED:
      return "ftol reached";
    case nlopt::XTOL_REACHED:
      return "xtol reached";
    case nlopt::MAXEVAL_REACHED:
      return "evaluation budget reached";
    case nlopt::MAXTIME_REACHED:
      return "time budget reached";
    case nlopt::ROUNDOFF_LIMITED:
      return "roundoff limited";
    case nlopt::FORCED_STOP:
      return "forced stop";
    default:
      return "failure " + std::to_string(static_cast<int>(r));
  }
}

nlopt::algorithm algorithm_of(const std::string& name) {
  if (name == "direct-l") return nlopt::GN_DIRECT_L;
  if (name == "crs2") return nlopt::GN_CRS2_LM;
  if (name == "mlsl") return nlopt::G_MLSL_LDS;
  if (name == "bobyqa") return nlopt::LN_BOBYQA;
  if (name == "cobyla") return nlopt::LN_COBYLA;
  return nlopt::LD_LBFGS;
}

MinimizeResult run_nlopt(Search& search, bool use_gradient) {
  const MinimizeOptions& o = search.options();
  const unsigned n = static_cast<unsigned>(search.dimension());
  nlopt::opt opt(algorithm_of(o.optimizer), n);
  opt.set_lower_bounds(std::vector<double>(n, 0.0));
  opt.set_upper_bounds(std::vector<double>(n, 1.0));
  opt.set_maxeval(o.max_evaluations);
  opt.set_xtol_abs(o.x_tolerance);
  if (o.optimizer == "crs2" || o.optimizer == "mlsl") opt.set_population(0);
  // Local derivative-free methods start with a trust region of 5 % of the box: NLopt's
  // default (a quarter of the box) leaves the start's basin on a multimodal objective.
  if (o.optimizer == "bobyqa" || o.optimizer == "cobyla") {
    opt.set_initial_step(std::vector<double>(n, 0.05));
  }
  // Deterministic runs: NLopt's stochastic methods draw from its own generator.
  nlopt::srand(12345);
  if (o.optimizer == "mlsl") {
    nlopt::opt local(use_gradient ? nlopt::LD_LBFGS : nlopt::LN_BOBYQA, n);
    local.set_xtol_abs(o.x_tolerance);
    local.set_maxeval(std::max(5, o.max_evaluations / 10));
    opt.set_local_optimizer(local);
  }
  auto callback = [](unsigned, const double* s, double* grad, void* data) {
    return static_cast<Search*>(data)->f(s, grad);
  };
  opt.set_min_objective(callback, &search);
  std::vector<double> s = search.start();
  double value = 0;
  nlopt::result r;
  try {
    r = opt.optimize(s, value);
  } catch (const nlopt::roundoff_limited&) {
    r = nlopt::ROUNDOFF_LIMITED;
  } catch (const std::runtime_error& e) {
    // NLopt reports a generic failure as runtime_error; our own exceptions are
    // std::invalid_argument or other types and propagate.
    if (std::string(e.what()).find("nlopt") == std::string::npos) throw;
    r = nlopt::FAILURE;
  }
  return search.result("NLopt " + o.optimizer + ": " + nlopt_result_name(r));
}

// Ceres' GradientProblemSolver is unconstrained: s = (1 + sin z)/2 maps ℝ onto [0, 1].
class CeresFunction final : public ceres::FirstOrderFunction {
 public:
  explicit CeresFunction(Search& search) : search_(search) {}
  bool Evaluate(const double* z, double* cost, double* gradient) const override {
    const std::size_t n = search_.dimension();
    std::vector<double> s(n), ds(n);
    for (std::size_t i = 0; i < n; ++i) {
      s[i] = 0.5 * (1.0 + std::sin(z[i]));
      ds[i] = 0.5 * std::cos(z[i]);
    }
    std::vector<double> grad(n);
    *cost = search_.f(s.data(), gradient != nullptr ? grad.data() : nullptr);
    if (gradient != nullptr) {
      for (std::size_t i = 0; i < n; ++i) gradient[i] = grad[i] * ds[i];
    }
    return std::isfinite(*cost);
  }
  int NumParameters() const override { return static_cast<int>(search_.dimension()); }

 private:
  Search& search_;
};

MinimizeResult run_ceres(Search& search) {
  const std::size_t n = search.dimension();
  std::vector<double> z(n);
  const std::vector<double> s0 = search.start();
  for (std::size_t i = 0; i < n; ++i) z[i] = std::asin(std::clamp(2 * s0[i] - 1, -0.999, 0.999));
  ceres::GradientProblem problem(new CeresFunction(search));
  ceres::GradientProblemSolver::Options options;
  options.line_search_direction_type = ceres::LBFGS;
  options.max_num_iterations = std::max(1, search.options().max_evaluations / 4);
  options.parameter_tolerance = search.options().x_tolerance;
  options.logging_type = ceres::SILENT;
  ceres::GradientProblemSolver::Summary summary;
  ceres::Solve(options, problem, z.data(), &summary);
  return search.result("Ceres LBFGS: " + summary.message);
}

MinimizeResult run_grid(Search& search) {
  const std::size_t n = search.dimension();
  const int points = search.options().max_evaluations;
  if (points < 2) throw std::invalid_argument("grid needs at least 2 points per gain");
  std::vector<int> index(n, 0);
  std::vector<double> s(n);
  while (true) {
    for (std::size_t i = 0; i < n; ++i) s[i] = static_cast<double>(index[i]) / (points - 1);
    search.f(s.data(), nullptr);
    std::size_t k = 0;
    while (k < n && ++index[k] == points) index[k++] = 0;
    if (k == n) break;
  }
  return search.result("grid of " + std::to_string(points) + " points per gain");
}

}  // namespace

double search_coordinate(const MinimizeOptions& o, std::size_t i, double g) {
  const double range = o.upper.at(i) - o.lower.at(i);
  const double c = o.log_offset.empty() ? 0.0 : o.log_offset.at(i);
  if (c > 0) return std::log1p((g - o.lower[i]) / c) / std::log1p(range / c);
  return (g - o.lower[i]) / range;
}

MinimizeResult minimize(const Objective& objective, const MinimizeOptions& options) {
  options.validate(objective.dimension());
  const bool gradient = optimizer_needs_gradient(options.optimizer);
  if (gradient && !objective.has_gradient()) {
    throw std::invalid_argument("optimizer '" + options.optimizer +
                                "' needs a gradient, which this objective (the oracle) lacks");
  }
  Search search(objective, options);
  if (options.optimizer == "grid") return run_grid(search);
  if (options.optimizer == "ceres") return run_ceres(search);
  return run_nlopt(search, gradient || (options.optimizer == "mlsl" && objective.has_gradient()));
}

}  // namespace flextune::tune
