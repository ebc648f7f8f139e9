// Ordinary kriging (a Gaussian process with a constant mean) for a handful of exact
// observations: the learning loop's second model (tune/learn.hpp, LearnModel::kriging),
// beside the anchored committee.
//
//   y(x) = μ + Z(x),   Cov(Z(x), Z(x')) = σ² (k(x, x') + g·[x = x']),
//   k = Matérn 5/2 on d = |diag(1/ℓ) (x − x')|:  (1 + √5 d + 5 d²/3) exp(−√5 d),
//
// one length-scale ℓ_i per input (ARD). μ and σ² have closed forms given ℓ (generalised
// least squares), so the fit maximises the concentrated likelihood over log ℓ alone,
// −(N log σ̂² + log det R)/2, by BOBYQA from a few fixed starts and the last fit's ℓ (a warm
// start), on at most 150 of the observations (an even spread by index) when there are
// more; no random start, so a fit depends on its data alone. The prediction's standard
// deviation is the kriging error including μ's uncertainty:
//   s² = σ̂² (1 − rᵀR⁻¹r + (1 − 1ᵀR⁻¹r)² / 1ᵀR⁻¹1),
// zero at an observation, growing between them by construction — the property the
// committee's spread lacks (docs/tuning.md: its errors next to runs were up to 128 spreads).
//
// Written here rather than taken from a library: Debian packages no C++ Gaussian-process
// library (limbo, libgp and GPy's C++ ports are not packaged); what it needs is Eigen's
// Cholesky factorisation and NLopt's BOBYQA, both dependencies already.
#pragma once

#include <Eigen/Dense>

#include <vector>

namespace flextune::surrogate {

struct KrigingOptions {
  /// g, the nugget, relative to σ² (> 0, < 1): the observations are exact, and g only keeps
  /// R well conditioned when two runs are close (a factorisation that fails raises it
  /// tenfold). Its noise, σ√g, must stay below the loop's tolerance (1e-3 in log J): with
  /// 1e-6 and σ ≈ 1.4 it was 1.4e-3, and Branin seed 1004 crept to a stop 2 % short.
  /// Chosen with the loop (benchmarks/learn_analytic, learn_loop; choosing seeds only):
  /// Branin 1001-1030, 1e-6 / 1e-8 / 1e-10: 30 / 30 / 29 of 30 within 1 %; Hartmann-6
  /// 1001-1010: 8 / 8 / 8 of 10 in 92 / 91 / 93 evaluations mean; the arm, seeds 11, 13, 14,
  /// 31-33: 144 / 144 / 144 of 144 within 1 % in 7.54 / 7.42 / 7.43 runs mean.
  double nugget = 1e-8;
  /// Bounds of each length-scale ℓ_i in the input's unit (inputs span [−1, 1], width 2):
  /// 0 < min_length_scale < max_length_scale.
  double min_length_scale = 0.02, max_length_scale = 20.0;
  /// Likelihood evaluations per BOBYQA start (≥ 10).
  int max_likelihood_evaluations = 200;
  /// Throws std::invalid_argument naming the field, its value and the rule.
  void validate() const;
};

class Kriging {
 public:
  /// X: inputs × observations (inputs scaled to [−1, 1], at most 64 of them), y: exact
  /// targets, at least one. With warm_start and a fit of the same input count before, the
  /// last length-scales are one of the starts.
  void fit(const Eigen::MatrixXd& X, const Eigen::VectorXd& y, const KrigingOptions& options,
           bool warm_start);
  bool fitted() const { return observations_ > 0; }

  struct Prediction {
    double mean = 0;  ///< in the targets' unit
    double std = 0;   ///< the kriging standard error (0 at an observation)
  };
  /// At x (inputs() values). Thread-safe.
  Prediction predict(const double* x) const;
  int inputs() const { return static_cast<int>(X_.rows()); }
  /// The fitted length-scales, one per input.
  const Eigen::VectorXd& length_scales() const { return length_scale_; }
  /// σ̂², in the targets' unit squared.
  double process_variance() const { return variance_ * scale_ * scale_; }

 private:
  void factorise(const Eigen::VectorXd& length_scale);

  KrigingOptions options_;
  Eigen::MatrixXd X_;  ///< inputs × observations
  Eigen::VectorXd t_;  ///< standardised targets
  double offset_ = 0, scale_ = 1;
  int observations_ = 0;
  Eigen::VectorXd length_scale_;
  /// L of R = L Lᵀ. Kept as a matrix, not as an Eigen::LLT, whose status field is
  /// uninitialised until a factorisation and so cannot be copied before the first fit.
  Eigen::MatrixXd lower_;
  Eigen::VectorXd alpha_;   ///< R⁻¹ (t − μ̂ 1)
  Eigen::VectorXd r_inv1_;  ///< R⁻¹ 1
  double one_r_inv_one_ = 1, mu_ = 0, variance_ = 1;
};

}  // namespace flextune::surrogate
