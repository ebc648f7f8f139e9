// Scaled conjugate gradient (M. F. Møller, Neural Networks 6, 525–533, 1993; the chapter's
// eqs. 19–23): conjugate directions without a line search. The curvature along the
// direction p comes from a finite difference of gradients, s = (E'(w + σp) − E'(w))/σ,
// and is regularised by λ|p|² (the step α = μ / (pᵀs + λ|p|²), eq. 23), with λ raised
// or lowered by the comparison parameter Δ as a trust region would be.
#pragma once

#include <Eigen/Dense>

#include <functional>
#include <string>

namespace flextune::surrogate {

struct ScgOptions {
  /// Iteration cap, ≥ 1.
  int max_iterations = 2000;
  /// Stop when |E'(w)|₂ ≤ gradient_tolerance, ≥ 0.
  double gradient_tolerance = 1e-9;
  /// σ of the finite difference: σ_k = sigma / |p_k| (Møller: 0 < σ ≤ 1e-4).
  double sigma = 1e-5;
  /// Initial λ (Møller: 0 < λ₁ ≤ 1e-6).
  double lambda_initial = 1e-6;
  /// Restart with the steepest descent direction every this many successful steps;
  /// 0: the number of parameters (Møller's choice).
  int restart_interval = 0;
  /// Stop when E falls by less than this relative amount over 50 successful steps (≥ 0;
  /// 0 disables).
  double relative_function_tolerance = 0.0;

  /// Throws std::invalid_argument naming the field, its value and the rule.
  void validate() const;
};

enum class ScgTermination {
  gradient_tolerance,  ///< converged: |E'| small
  function_tolerance,  ///< E stopped decreasing
  max_iterations,
  stopped_by_callback,  ///< e.g. validation early stopping
  not_finite,           ///< E or E' became NaN/inf at the start
};
std::string to_string(ScgTermination t);

struct ScgSummary {
  ScgTermination termination = ScgTermination::max_iterations;
  int iterations = 0;
  int gradient_evaluations = 0;
  double initial_value = 0, final_value = 0;
  double final_gradient_norm = 0;
};

/// E and E' at w: returns E, writes the gradient (resized by the callee if needed).
using ValueAndGradient = std::function<double(const Eigen::VectorXd& w, Eigen::VectorXd& grad)>;
/// Called after each accepted step with the iteration and w; return false to stop.
using ScgCallback = std::function<bool(int iteration, const Eigen::VectorXd& w, double value)>;

/// Minimises E from w (updated in place). Throws std::invalid_argument on bad options.
ScgSummary scg_minimize(const ValueAndGradient& f, Eigen::VectorXd& w, const ScgOptions& options,
                        const ScgCallback& callback = {});

}  // namespace flextune::surrogate
