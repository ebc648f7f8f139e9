// Box-constrained minimisation of an Objective by NLopt (DIRECT-L, CRS2, MLSL, BOBYQA,
// COBYLA, L-BFGS), Ceres (GradientProblemSolver) or a grid (the chapter's sweep).
//
// The optimisers see f = log C: the criterion spans six decades across the domain, and
// its logarithm is far better scaled for every method. An infeasible point (unstable, or
// predicted unstable) gets the worst feasible log C seen so far plus a margin of 5 (a
// factor e⁵ ≈ 150), so the search is pushed back from the stability cliff without a
// discontinuity to +∞; the best *feasible* point is what is returned.
//
// Requirements (upper bounds on metrics) enter the optimisers that cannot take
// constraints as an exact penalty: a feasible point that violates them by a relative
// amount v scores log J + violation_penalty·v, so the penalised minimum lies on the
// constraint (for penalties above the Lagrange multiplier, which in these log units is of
// order one). COBYLA and ISRES get them as NLopt constraints. Either way, only a point
// that meets every requirement is returned as feasible.
#pragma once

#include <flextune/tune/objective.hpp>

#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace flextune::tune {

/// The optimisers minimize() runs. cobyla and isres take the requirements as NLopt
/// inequality constraints; every other one sees them through the penalty above.
/// brent: one variable only, Brent's bounded minimisation (parabolic interpolation with
/// golden-section steps) from `start` (robust tuning's 1-D worst-point search).
enum class Optimizer { direct_l, crs2, mlsl, isres, bobyqa, cobyla, lbfgs, ceres, grid, brent };
/// "direct-l", "crs2", "mlsl", "isres", "bobyqa", "cobyla", "lbfgs", "ceres", "grid", "brent".
std::string_view optimizer_name(Optimizer optimizer);
/// Throws std::invalid_argument naming the value and the accepted names.
Optimizer parse_optimizer(std::string_view name);
std::vector<std::string> optimizer_names();
/// Whether the optimiser needs the objective's gradient (lbfgs, ceres).
bool optimizer_needs_gradient(Optimizer optimizer);
/// Whether it handles the requirements as constraints itself (cobyla, isres).
bool optimizer_takes_constraints(Optimizer optimizer);

/// Why a search stopped: one closed list for every method (NLopt's results, Ceres'
/// termination types, the grid, and tune()'s corrected-surrogate steps).
enum class Termination {
  /// the method's own convergence test (NLopt success; Ceres' tolerances), or an accepted
  /// J = 0 (kSmallestObjective), which no point improves
  converged,
  x_tolerance,       ///< a step changed every gain by less than x_tolerance
  f_tolerance,       ///< the objective changed by less than the method's tolerance
  budget,            ///< max_evaluations (or Ceres' iteration limit) spent
  grid_complete,     ///< every grid point evaluated
  roundoff_limited,  ///< NLopt: rounding errors stopped progress
  unsettled_step,    ///< tune(): a corrected-surrogate step landed where the oracle did not settle
  failure,           ///< the method reported a failure
};
/// "converged", "x-tolerance", "f-tolerance", "budget", "grid-complete", "roundoff-limited",
/// "unsettled-step", "failure".
std::string_view termination_name(Termination termination);
/// A sentence for reports, e.g. "the evaluation budget was spent".
std::string_view termination_description(Termination termination);

struct MinimizeOptions {
  Optimizer optimizer = Optimizer::direct_l;
  std::vector<double> lower, upper;  ///< bounds per gain, lower < upper, finite
  std::vector<double> start;         ///< local methods' start (empty: the box centre)
  /// Per gain (or empty): > 0 searches that gain in the coordinate log(g − lower + offset)
  /// instead of g, which spreads the evaluations over decades when the range is much wider
  /// than the scale on which the criterion changes (offset, in the gain's unit); 0: linear.
  std::vector<double> log_offset;
  /// Upper bounds of the objective's requirement values (one per requirement_names()
  /// entry, or empty: none). A point is accepted when it is feasible and every value is
  /// ≤ its bound; violations are measured relative to |bound| (1 for a bound of 0).
  std::vector<double> requirement_bounds;
  /// Per unit of relative violation, in log J (the exact penalty of the methods that do not
  /// take constraints; see the top of this file). > 0. Chosen on the 12 problems of
  /// `benchmarks/tune_requirements --seed 7` (oracle strategy, 120 runs; mean / worst
  /// regret): 1: 0.69 % / 8.0 %; 2: 0.18 / 1.86; 3: 0.17 / 1.86; 5 and 10: 0.35 / 2.08;
  /// 30: 0.37 / 2.08 and one problem left without a feasible design.
  double violation_penalty = 3.0;
  int max_evaluations = 200;  ///< ≥ 1; for "grid": the number of points per gain
  /// Stop when a step changes every gain by less than this fraction of its range (of its
  /// logarithmic coordinate's range for a gain with a log_offset).
  double x_tolerance = 1e-4;
  /// Local methods' initial step, as a fraction of each coordinate's range.
  double initial_step = 0.05;
  /// Throws std::invalid_argument naming the field and value.
  void validate(std::size_t dimension) const;
};

struct MinimizeResult {
  /// The best accepted point; if none was accepted, the least-violating feasible point
  /// (and failing that, the stable run of least J, else the first run, else the box centre).
  std::vector<double> x;
  double objective = 0;                    ///< J there (+∞ if not feasible)
  std::vector<double> requirement_values;  ///< there (empty if none evaluated)
  bool feasible = false;                   ///< x is accepted: feasible and every requirement holds
  /// Σ relative violations at x (0 when feasible; +∞ when no feasible point was seen).
  double violation = 0;
  Termination termination = Termination::failure;
  long evaluations = 0;  ///< of the objective, by this call
};

MinimizeResult minimize(const Objective& objective, const MinimizeOptions& options);

/// Σ over requirements of the relative excess max(0, (v − b)/|b|) (|b| → 1 for b = 0), as
/// minimize() measures it: each term capped at 10 (so that an unsettled run's infinite
/// settling time stays comparable), a NaN value (a metric the run never reached) counting 1.
double requirement_violation(const std::vector<double>& values, const std::vector<double>& bounds);
/// Whether a is the better answer: an accepted one beats one that is not; then the lower
/// objective among accepted ones, the smaller violation among the rest.
bool better_result(const MinimizeResult& a, const MinimizeResult& b);
/// The order of runs that did not settle as answers (smaller first): a stable run before one
/// that diverged (a design shown unstable says that nothing in the bounds is stable), then
/// the smaller J (NaN last). minimize()'s and the learn loop's answer when nothing settles.
std::pair<int, double> unsettled_rank(const Evaluation& e);

/// One requirement's excess counts at most this much (an infinite settling time must not
/// make the penalty infinite: DIRECT needs finite values).
constexpr double kMaxRequirementExcess = 10.0;
/// requirement_violation()'s term for one requirement: the relative excess
/// (v − b)/|b| (|b| → 1 for b = 0; ≤ 0 when it holds), capped at kMaxRequirementExcess, 1
/// for a NaN value.
double requirement_excess(double value, double bound);

/// The unit cube the searches work in: s_i ∈ [0, 1] maps onto [lower_i, upper_i] linearly,
/// or, with log_offset_i > 0, through g − lower + c = c·e^(s·log(1 + range/c)).
class SearchCoordinates {
 public:
  SearchCoordinates(std::vector<double> lower, std::vector<double> upper,
                    std::vector<double> log_offset);
  std::size_t dimension() const { return lower_.size(); }
  /// The gain at s (clamped to [0, 1]; never beyond the bounds, even by rounding).
  double gain_of(std::size_t i, double s) const;
  double coordinate_of(std::size_t i, double gain) const;
  /// dg/ds at the gain.
  double slope(std::size_t i, double gain) const;
  std::vector<double> to_gains(const double* s) const;

 private:
  std::vector<double> lower_, upper_, log_offset_;
  std::vector<double> log_span_;  ///< log(1 + range/offset) per gain; 0: linear
};

/// Where gain i lies in the coordinate the search uses, 0 at its lower bound and 1 at its
/// upper bound (linear, or logarithmic with options.log_offset).
double search_coordinate(const MinimizeOptions& options, std::size_t i, double gain);

}  // namespace flextune::tune
