#include <flextune/tune/minimize.hpp>
#include <flextune/util/joined.hpp>
#include <flextune/util/named.hpp>

#include <ceres/gradient_problem.h>
#include <ceres/gradient_problem_solver.h>
#include <nlopt.hpp>

#include <flextune/util/number_text.hpp>

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace flextune::tune {

namespace {

struct OptimizerInfo {
  Optimizer value;
  std::string_view name;
  bool gradient, constraints;
};

constexpr OptimizerInfo kOptimizers[] = {
    {Optimizer::direct_l, "direct-l", false, false}, {Optimizer::crs2, "crs2", false, false},
    {Optimizer::mlsl, "mlsl", false, false},         {Optimizer::isres, "isres", false, true},
    {Optimizer::bobyqa, "bobyqa", false, false},     {Optimizer::cobyla, "cobyla", false, true},
    {Optimizer::lbfgs, "lbfgs", true, false},        {Optimizer::ceres, "ceres", true, false},
    {Optimizer::grid, "grid", false, false},         {Optimizer::brent, "brent", false, false},
};

const OptimizerInfo& info(Optimizer o) {
  return util::entry_of(kOptimizers, o);
}

}  // namespace

std::string_view optimizer_name(Optimizer optimizer) {
  return info(optimizer).name;
}

std::vector<std::string> optimizer_names() {
  return util::names_of(kOptimizers);
}

Optimizer parse_optimizer(std::string_view name) {
  if (const OptimizerInfo* i = util::entry_named(kOptimizers, name)) return i->value;
  throw std::invalid_argument("unknown optimizer '" + std::string(name) + "' (expected " +
                              util::joined(optimizer_names()) + ")");
}

namespace {

constexpr util::Named<Termination> kTerminations[] = {
    {Termination::converged, "converged", "the method's convergence test was met"},
    {Termination::x_tolerance, "x-tolerance", "a step moved every gain by less than x_tolerance"},
    {Termination::f_tolerance, "f-tolerance",
     "the objective changed by less than the method's tolerance"},
    {Termination::budget, "budget", "the evaluation budget was spent"},
    {Termination::grid_complete, "grid-complete", "every grid point was evaluated"},
    {Termination::roundoff_limited, "roundoff-limited", "rounding errors stopped progress"},
    {Termination::unsettled_step, "unsettled-step",
     "a corrected-surrogate step landed where the oracle's run does not settle"},
    {Termination::failure, "failure", "the method reported a failure"},
};

const util::Named<Termination>& info(Termination t) {
  return util::entry_of(kTerminations, t);
}

}  // namespace

std::string_view termination_name(Termination termination) {
  return info(termination).name;
}
std::string_view termination_description(Termination termination) {
  return info(termination).description;
}

bool optimizer_needs_gradient(Optimizer optimizer) {
  return info(optimizer).gradient;
}
bool optimizer_takes_constraints(Optimizer optimizer) {
  return info(optimizer).constraints;
}

void MinimizeOptions::validate(std::size_t dimension) const {
  (void)info(optimizer);  // a value outside the enum is a programming error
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
  if (!(initial_step > 0 && initial_step <= 1)) {
    throw std::invalid_argument("initial_step = " + util::number_text(initial_step) +
                                ": must be in (0, 1]");
  }
  if (!(std::isfinite(violation_penalty) && violation_penalty > 0)) {
    throw std::invalid_argument("violation_penalty = " + util::number_text(violation_penalty) +
                                ": must be finite and > 0");
  }
  for (double b : requirement_bounds) {
    if (!std::isfinite(b)) {
      throw std::invalid_argument("requirement bound " + util::number_text(b) + ": must be finite");
    }
  }
}

namespace {

constexpr double kInfeasibleMargin = 5.0;
constexpr double kInfinity = std::numeric_limits<double>::infinity();
/// COBYLA and ISRES see each constraint tightened by this relative margin: they converge
/// onto the constraint from either side, and a point a rounding error beyond a bound is
/// not accepted; aiming 0.1 % inside keeps their last iterates acceptable.
constexpr double kConstraintMargin = 1e-3;

// Works in s ∈ [0, 1]ⁿ (each gain scaled by its range, or its log coordinate by that
// coordinate's range), on f = log J with the penalties.
class Search {
 public:
  Search(const Objective& objective, const MinimizeOptions& options)
      : objective_(objective),
        options_(options),
        n_(objective.dimension()),
        coordinates_(options.lower, options.upper, options.log_offset) {}

  double gain_of(std::size_t i, double s) const { return coordinates_.gain_of(i, s); }
  double coordinate_of(std::size_t i, double g) const { return coordinates_.coordinate_of(i, g); }
  /// dg/ds.
  double slope(std::size_t i, double g) const { return coordinates_.slope(i, g); }
  std::vector<double> to_gains(const double* s) const { return coordinates_.to_gains(s); }

  std::size_t requirement_count() const { return options_.requirement_bounds.size(); }

  /// An accepted run has J = 0 (kSmallestObjective): no point can do better.
  bool reached_zero() const { return !best_.empty() && best_objective_ <= kSmallestObjective; }

  /// Requirement j's relative excess (≤ 0 holds), capped; NaN counts as violated.
  double relative_excess(std::size_t j, double value) const {
    return requirement_excess(value, options_.requirement_bounds[j]);
  }

  // f(s) and, when grad != nullptr, ∂f/∂s. With `penalise_requirements` false (the
  // constrained methods) a violating point scores its plain log J; its violations go to
  // the constraints (constraints()).
  double f(const double* s, double* grad, bool penalise_requirements = true) {
    const std::vector<double> g = to_gains(s);
    Evaluation e;
    std::vector<double> dJ(n_, 0.0);
    if (grad != nullptr) {
      e = objective_.evaluate_with_gradient(g.data(), dJ.data());
    } else {
      e = objective_.evaluate(g.data());
    }
    ++evaluations_;
    if (e.requirement_values.size() != requirement_count()) {
      throw std::logic_error(
          "the objective returned " + std::to_string(e.requirement_values.size()) +
          " requirement values for " + std::to_string(requirement_count()) + " bounds");
    }
    last_s_.assign(s, s + n_);
    last_excess_.assign(requirement_count(), 1.0);
    const bool finite = is_valid_objective(e.objective);
    const double log_j = finite ? std::log(std::max(e.objective, kSmallestObjective)) : 0.0;
    double value;
    if (e.feasible && finite) {
      double violation = 0;
      for (std::size_t j = 0; j < requirement_count(); ++j) {
        last_excess_[j] = relative_excess(j, e.requirement_values[j]);
        violation += std::max(0.0, last_excess_[j]);
      }
      value = log_j + (penalise_requirements ? options_.violation_penalty * violation : 0.0);
      worst_feasible_ = std::max(worst_feasible_, value);
      if (violation == 0) {
        if (log_j < best_value_) {
          best_value_ = log_j;
          best_ = g;
          best_objective_ = e.objective;
          best_values_ = e.requirement_values;
        }
      } else if (violation < least_violation_) {
        least_violation_ = violation;
        least_violating_ = g;
        least_violating_objective_ = e.objective;
        least_violating_values_ = e.requirement_values;
      }
    } else {
      const double base = std::isfinite(worst_feasible_) ? worst_feasible_ : 0.0;
      value = (finite ? std::max(log_j, base) : base) + kInfeasibleMargin;
      // The answer when nothing settles (the first run, shown unstable, had told the user
      // nothing in the bounds was stable).
      const std::pair<int, double> rank = unsettled_rank(e);
      if (fallback_.empty() || rank < fallback_rank_) {
        fallback_ = g;
        fallback_values_ = e.requirement_values;
        fallback_rank_ = rank;
      }
    }
    if (grad != nullptr) {
      const bool smooth = e.feasible && finite && e.objective > kSmallestObjective;
      for (std::size_t i = 0; i < n_; ++i) {
        grad[i] = smooth ? dJ[i] / e.objective * slope(i, g[i]) : 0.0;
      }
    }
    return value;
  }

  /// The constraints at s (relative excess per requirement, ≤ 0 holds), from the last
  /// evaluation when it was at s (NLopt asks for the objective first at each point).
  void constraints(const double* s, double* out) {
    if (last_s_.size() != n_ || !std::equal(last_s_.begin(), last_s_.end(), s)) {
      f(s, nullptr, false);
    }
    for (std::size_t j = 0; j < requirement_count(); ++j)
      out[j] = last_excess_[j] + kConstraintMargin;
  }

  MinimizeResult result(Termination termination) const {
    MinimizeResult r;
    r.termination = termination;
    r.evaluations = evaluations_;
    if (!best_.empty()) {
      r.x = best_;
      r.objective = best_objective_;
      r.requirement_values = best_values_;
      r.feasible = true;
      r.violation = 0;
    } else if (!least_violating_.empty()) {
      r.x = least_violating_;
      r.objective = least_violating_objective_;
      r.requirement_values = least_violating_values_;
      r.violation = least_violation_;
    } else {
      r.x = fallback_.empty() ? to_gains(std::vector<double>(n_, 0.5).data()) : fallback_;
      r.requirement_values = fallback_values_;
      r.objective = std::numeric_limits<double>::infinity();
      r.violation = std::numeric_limits<double>::infinity();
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
  SearchCoordinates coordinates_;
  long evaluations_ = 0;
  double best_value_ = std::numeric_limits<double>::infinity();
  double worst_feasible_ = -std::numeric_limits<double>::infinity();
  double best_objective_ = std::numeric_limits<double>::infinity();
  std::vector<double> best_, best_values_;
  double least_violation_ = std::numeric_limits<double>::infinity();
  double least_violating_objective_ = std::numeric_limits<double>::infinity();
  std::vector<double> least_violating_, least_violating_values_;
  std::vector<double> fallback_, fallback_values_;
  std::pair<int, double> fallback_rank_{1, kInfinity};
  std::vector<double> last_s_, last_excess_;
};

Termination termination_of(nlopt::result r) {
  switch (r) {
    case nlopt::SUCCESS:
    case nlopt::STOPVAL_REACHED:
      return Termination::converged;
    case nlopt::FTOL_REACHED:
      return Termination::f_tolerance;
    case nlopt::XTOL_REACHED:
      return Termination::x_tolerance;
    case nlopt::MAXEVAL_REACHED:
    case nlopt::MAXTIME_REACHED:
      return Termination::budget;
    case nlopt::ROUNDOFF_LIMITED:
      return Termination::roundoff_limited;
    default:
      return Termination::failure;
  }
}

Termination termination_of(ceres::TerminationType t) {
  switch (t) {
    case ceres::CONVERGENCE:
      return Termination::converged;
    case ceres::NO_CONVERGENCE:
      return Termination::budget;
    default:
      return Termination::failure;
  }
}

nlopt::algorithm algorithm_of(Optimizer o) {
  switch (o) {
    case Optimizer::direct_l:
      return nlopt::GN_DIRECT_L;
    case Optimizer::crs2:
      return nlopt::GN_CRS2_LM;
    case Optimizer::mlsl:
      return nlopt::G_MLSL_LDS;
    case Optimizer::isres:
      return nlopt::GN_ISRES;
    case Optimizer::bobyqa:
      return nlopt::LN_BOBYQA;
    case Optimizer::cobyla:
      return nlopt::LN_COBYLA;
    case Optimizer::lbfgs:
      return nlopt::LD_LBFGS;
    case Optimizer::ceres:
    case Optimizer::grid:
    case Optimizer::brent:
      break;
  }
  throw std::logic_error("not an NLopt optimizer");
}

// NLopt's C++ wrapper turns any other exception thrown in a callback into
// std::runtime_error("nlopt failure") (an invalid_argument into "nlopt invalid argument"),
// losing its message, and a failure is a termination here: a run farm that failed, or a
// user objective that threw, would end the search quietly with a wrong answer. So the
// callbacks keep the exception, stop NLopt, and it is rethrown after optimize().
//
// The budget is enforced here too: NLopt's DIRECT checks maxeval only after a division's
// points, so with a budget of 1 it ran 2 oracle runs (tune --oracle-budget 1 reported 2).
// A call past the budget stops the search before it evaluates, as the budget's end.
//
// An accepted run with J = 0 stops it too, as converged: nothing can improve on it, and
// NLopt's stopval would not serve: it compares the value NLopt sees, which for COBYLA and
// ISRES is log J of a point that may break a requirement (before this stop DIRECT-L, CRS2,
// MLSL and ISRES spent their whole budget after a zero: test_optimizers).
struct NloptContext {
  Search* search;
  bool constrained;
  std::exception_ptr failure;
  int budget = 0;
  int evaluations = 0;
  bool budget_spent = false;
  bool zero_reached = false;

  double objective(const double* s, double* grad) {
    // (CRS2 fills its population without looking at the stop flag: it calls again.)
    if (zero_reached) throw nlopt::forced_stop();
    if (evaluations >= budget) {
      budget_spent = true;
      throw nlopt::forced_stop();
    }
    ++evaluations;
    const double value = search->f(s, grad, !constrained);
    if (search->reached_zero()) {
      zero_reached = true;
      throw nlopt::forced_stop();
    }
    return value;
  }

  template <class F>
  auto guarded(F&& f) -> decltype(f()) {
    try {
      return f();
    } catch (const nlopt::forced_stop&) {
      throw;
    } catch (const nlopt::roundoff_limited&) {
      throw;
    } catch (...) {
      if (!failure) failure = std::current_exception();
      throw nlopt::forced_stop();
    }
  }
};

MinimizeResult run_nlopt(Search& search, bool use_gradient) {
  const MinimizeOptions& o = search.options();
  const unsigned n = static_cast<unsigned>(search.dimension());
  nlopt::opt opt(algorithm_of(o.optimizer), n);
  opt.set_lower_bounds(std::vector<double>(n, 0.0));
  opt.set_upper_bounds(std::vector<double>(n, 1.0));
  opt.set_maxeval(o.max_evaluations);
  opt.set_xtol_abs(o.x_tolerance);
  if (o.optimizer == Optimizer::crs2 || o.optimizer == Optimizer::mlsl ||
      o.optimizer == Optimizer::isres) {
    opt.set_population(0);
  }
  // Local derivative-free methods start with a trust region of 5 % of the box: NLopt's
  // default (a quarter of the box) leaves the start's basin on a multimodal objective.
  if (o.optimizer == Optimizer::bobyqa || o.optimizer == Optimizer::cobyla) {
    opt.set_initial_step(std::vector<double>(n, o.initial_step));
  }
  // Deterministic runs: NLopt's stochastic methods draw from its own generator.
  nlopt::srand(12345);
  if (o.optimizer == Optimizer::mlsl) {
    nlopt::opt local(use_gradient ? nlopt::LD_LBFGS : nlopt::LN_BOBYQA, n);
    local.set_xtol_abs(o.x_tolerance);
    local.set_maxeval(std::max(5, o.max_evaluations / 10));
    opt.set_local_optimizer(local);
  }
  NloptContext context{
      &search, optimizer_takes_constraints(o.optimizer) && search.requirement_count() > 0, {}};
  context.budget = o.max_evaluations;
  auto callback = [](unsigned, const double* s, double* grad, void* data) {
    auto* c = static_cast<NloptContext*>(data);
    return c->guarded([&] { return c->objective(s, grad); });
  };
  opt.set_min_objective(callback, &context);
  if (context.constrained) {
    auto constraints = [](unsigned, double* result, unsigned, const double* s, double*,
                          void* data) {
      auto* c = static_cast<NloptContext*>(data);
      c->guarded([&] { c->search->constraints(s, result); });
    };
    opt.add_inequality_mconstraint(constraints, &context,
                                   std::vector<double>(search.requirement_count(), 1e-6));
  }
  std::vector<double> s = search.start();
  double value = 0;
  nlopt::result r;
  try {
    r = opt.optimize(s, value);
  } catch (const nlopt::roundoff_limited&) {
    r = nlopt::ROUNDOFF_LIMITED;
  } catch (const nlopt::forced_stop&) {
    r = nlopt::FORCED_STOP;
  } catch (const std::runtime_error& e) {
    // NLopt reports a generic failure as std::runtime_error ("nlopt failure"); flextune's
    // own errors are std::invalid_argument or std::logic_error and propagate.
    if (std::string_view(e.what()).substr(0, 5) != "nlopt") throw;
    r = nlopt::FAILURE;
  }
  if (context.failure) std::rethrow_exception(context.failure);
  if (context.budget_spent) r = nlopt::MAXEVAL_REACHED;
  if (context.zero_reached) r = nlopt::STOPVAL_REACHED;
  return search.result(termination_of(r));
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
  return search.result(termination_of(summary.termination_type));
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
  return search.result(Termination::grid_complete);
}

// Brent's method (R. P. Brent, Algorithms for Minimization without Derivatives, 1973, ch. 5;
// the textbook "localmin"): a parabola through the three best points when it steps well
// inside the bracket, a golden-section step otherwise. Written out (40 lines) rather than
// taken from Boost.Math's brent_find_minima: Boost is not otherwise a dependency, and this
// one starts from the caller's point (the worst sample of a robust set) and stops on the
// evaluation budget.
MinimizeResult run_brent(Search& search) {
  if (search.dimension() != 1) {
    throw std::invalid_argument("optimizer 'brent' minimises over one variable, not " +
                                std::to_string(search.dimension()));
  }
  const double golden = 0.5 * (3.0 - std::sqrt(5.0));
  const double tol = search.options().x_tolerance;
  const int budget = search.options().max_evaluations;
  double a = 0, b = 1;
  double x = search.start()[0], w = x, v = x;
  double fx = search.f(&x, nullptr), fw = fx, fv = fx;
  double d = 0, e = 0;
  int used = 1;
  while (used < budget) {
    if (search.reached_zero()) return search.result(Termination::converged);
    const double m = 0.5 * (a + b);
    const double t1 = tol, t2 = 2 * t1;  // tol: a fraction of the range, as s is
    if (std::fabs(x - m) <= t2 - 0.5 * (b - a)) return search.result(Termination::x_tolerance);
    bool parabolic = false;
    if (std::fabs(e) > t1) {
      double r = (x - w) * (fx - fv), q = (x - v) * (fx - fw), p = (x - v) * q - (x - w) * r;
      q = 2 * (q - r);
      if (q > 0) p = -p;
      q = std::fabs(q);
      const double previous = e;
      if (std::fabs(p) < std::fabs(0.5 * q * previous) && p > q * (a - x) && p < q * (b - x)) {
        e = d;
        d = p / q;
        parabolic = true;
        const double u = x + d;
        if (u - a < t2 || b - u < t2) d = x < m ? t1 : -t1;
      }
    }
    if (!parabolic) {
      e = (x < m ? b : a) - x;
      d = golden * e;
    }
    double u = x + (std::fabs(d) >= t1 ? d : (d > 0 ? t1 : -t1));
    u = std::clamp(u, 0.0, 1.0);
    const double fu = search.f(&u, nullptr);
    ++used;
    if (fu <= fx) {
      (u < x ? b : a) = x;
      v = w, fv = fw, w = x, fw = fx, x = u, fx = fu;
    } else {
      (u < x ? a : b) = u;
      if (fu <= fw || w == x) {
        v = w, fv = fw, w = u, fw = fu;
      } else if (fu <= fv || v == x || v == w) {
        v = u, fv = fu;
      }
    }
  }
  return search.result(search.reached_zero() ? Termination::converged : Termination::budget);
}

}  // namespace

double requirement_violation(const std::vector<double>& values, const std::vector<double>& bounds) {
  if (values.size() != bounds.size()) {
    throw std::logic_error(std::to_string(values.size()) + " requirement values for " +
                           std::to_string(bounds.size()) + " bounds");
  }
  double violation = 0;
  for (std::size_t j = 0; j < bounds.size(); ++j)
    violation += std::max(0.0, requirement_excess(values[j], bounds[j]));
  return violation;
}

std::pair<int, double> unsettled_rank(const Evaluation& e) {
  return {e.stable() ? 0 : 1, std::isnan(e.objective) ? kInfinity : e.objective};
}

bool better_result(const MinimizeResult& a, const MinimizeResult& b) {
  if (a.feasible != b.feasible) return a.feasible;
  if (a.feasible) return a.objective < b.objective;
  return a.violation < b.violation;
}

double requirement_excess(double value, double bound) {
  const double scale = bound != 0 ? std::fabs(bound) : 1.0;
  const double r = (value - bound) / scale;
  if (std::isnan(r)) return 1.0;
  return std::min(r, kMaxRequirementExcess);
}

namespace {

// The search coordinate of gain g in [lo, hi] with log offset c (0: none), written once for
// SearchCoordinates and search_coordinate(): log(1 + (g − lo)/c) / span, linear where the
// span rounds to 0 (a range far below the offset: 0/0 there had left a tuned gain at its
// bound unnamed).
double log_span(double lo, double hi, double c) {
  return c > 0 ? std::log1p((hi - lo) / c) : 0.0;
}
double coordinate(double lo, double hi, double c, double span, double g) {
  if (span > 0) return std::log1p((g - lo) / c) / span;
  return (g - lo) / (hi - lo);
}

}  // namespace

SearchCoordinates::SearchCoordinates(std::vector<double> lower, std::vector<double> upper,
                                     std::vector<double> log_offset)
    : lower_(std::move(lower)),
      upper_(std::move(upper)),
      log_offset_(std::move(log_offset)),
      log_span_(lower_.size(), 0.0) {
  for (std::size_t i = 0; i < lower_.size() && !log_offset_.empty(); ++i) {
    log_span_[i] = log_span(lower_[i], upper_[i], log_offset_[i]);
  }
}

double SearchCoordinates::gain_of(std::size_t i, double s) const {
  const double si = std::clamp(s, 0.0, 1.0);
  const double lo = lower_[i], hi = upper_[i];
  if (log_span_[i] > 0) {
    // g − lower + c = c·e^(s·span): s = 0 and 1 give the bounds (clamped against rounding).
    return std::min(hi, lo + log_offset_[i] * std::expm1(si * log_span_[i]));
  }
  // At s = 1 the sum can round one ulp above upper; the network's domain check is exact
  // and a bound equal to the domain's edge is allowed, so cap it.
  return std::min(hi, lo + si * (hi - lo));
}

double SearchCoordinates::coordinate_of(std::size_t i, double g) const {
  const double c = log_offset_.empty() ? 0.0 : log_offset_[i];
  return coordinate(lower_[i], upper_[i], c, log_span_[i], g);
}

double SearchCoordinates::slope(std::size_t i, double g) const {
  if (log_span_[i] > 0) return (g - lower_[i] + log_offset_[i]) * log_span_[i];
  return upper_[i] - lower_[i];
}

std::vector<double> SearchCoordinates::to_gains(const double* s) const {
  std::vector<double> g(lower_.size());
  for (std::size_t i = 0; i < g.size(); ++i) g[i] = gain_of(i, s[i]);
  return g;
}

double search_coordinate(const MinimizeOptions& o, std::size_t i, double g) {
  const double lo = o.lower.at(i), hi = o.upper.at(i);
  const double c = o.log_offset.empty() ? 0.0 : o.log_offset.at(i);
  return coordinate(lo, hi, c, log_span(lo, hi, c), g);
}

MinimizeResult minimize(const Objective& objective, const MinimizeOptions& options) {
  options.validate(objective.dimension());
  const bool gradient = optimizer_needs_gradient(options.optimizer);
  const std::string name(optimizer_name(options.optimizer));
  if (gradient && !objective.has_gradient()) {
    throw std::invalid_argument("optimizer '" + name +
                                "' needs a gradient, which this objective (the oracle) lacks");
  }
  if (options.requirement_bounds.size() != objective.requirement_names().size()) {
    throw std::invalid_argument(
        "requirement_bounds has " + std::to_string(options.requirement_bounds.size()) +
        " entries for the objective's " + std::to_string(objective.requirement_names().size()) +
        " requirement metrics");
  }
  // A gradient method would see the penalty without its gradient (none is provided for
  // the requirement metrics) and stall on it.
  if (gradient && !options.requirement_bounds.empty()) {
    throw std::invalid_argument("optimizer '" + name +
                                "' follows gradients, and the requirements have none here: use "
                                "cobyla, isres or direct-l with requirements");
  }
  Search search(objective, options);
  if (options.optimizer == Optimizer::grid) return run_grid(search);
  if (options.optimizer == Optimizer::brent) return run_brent(search);
  if (options.optimizer == Optimizer::ceres) return run_ceres(search);
  return run_nlopt(search,
                   gradient || (options.optimizer == Optimizer::mlsl && objective.has_gradient()));
}

}  // namespace flextune::tune
