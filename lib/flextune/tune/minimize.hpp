// Box-constrained minimisation of an Objective by NLopt (DIRECT-L, CRS2, MLSL, BOBYQA,
// COBYLA, L-BFGS), Ceres (GradientProblemSolver) or a grid (the chapter's sweep).
//
// The optimisers see f = log C: the criterion spans six decades across the domain, and
// its logarithm is far better scaled for every method. An infeasible point (unstable, or
// predicted unstable) gets the worst feasible log C seen so far plus a margin of 5 (a
// factor e⁵ ≈ 150), so the search is pushed back from the stability cliff without a
// discontinuity to +∞; the best *feasible* point is what is returned.
#pragma once

#include <flextune/tune/objective.hpp>

#include <string>
#include <vector>

namespace flextune::tune {

/// Names accepted by minimize(): direct-l, crs2, mlsl, bobyqa, cobyla, lbfgs, ceres, grid.
std::vector<std::string> optimizer_names();
/// Whether the optimiser needs the objective's gradient (lbfgs, ceres).
bool optimizer_needs_gradient(const std::string& name);

struct MinimizeOptions {
  std::string optimizer = "direct-l";
  std::vector<double> lower, upper;  ///< bounds per gain, lower < upper, finite
  std::vector<double> start;         ///< local methods' start (empty: the box centre)
  /// Per gain (or empty): > 0 searches that gain in the coordinate log(g − lower + offset)
  /// instead of g, which spreads the evaluations over decades when the range is much wider
  /// than the scale on which the criterion changes (offset, in the gain's unit); 0: linear.
  std::vector<double> log_offset;
  int max_evaluations = 200;  ///< ≥ 1; for "grid": the number of points per gain
  /// Stop when a step changes every gain by less than this fraction of its range (of its
  /// logarithmic coordinate's range for a gain with a log_offset).
  double x_tolerance = 1e-4;
  /// Throws std::invalid_argument naming the field and value.
  void validate(std::size_t dimension) const;
};

struct MinimizeResult {
  std::vector<double> x;  ///< best feasible point (or the best point if none was feasible)
  double criterion = 0;   ///< C there (+∞ if infeasible)
  bool feasible = false;
  std::string termination;  ///< the optimiser's own reason
  long evaluations = 0;     ///< of the objective, by this call
};

MinimizeResult minimize(const Objective& objective, const MinimizeOptions& options);

/// Where gain i lies in the coordinate the search uses, 0 at its lower bound and 1 at its
/// upper bound (linear, or logarithmic with options.log_offset).
double search_coordinate(const MinimizeOptions& options, std::size_t i, double gain);

}  // namespace flextune::tune
