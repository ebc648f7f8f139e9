// Levenberg–Marquardt training of an Mlp through Ceres (internal to the surrogate
// module: Ceres stays out of public headers). One residual per pattern, net(u_n) − t_n,
// with the analytic Jacobian from back-propagation. A censored pattern (t_n is only a
// lower bound) has the residual min(0, net(u_n) − t_n).
#pragma once

#include <flextune/surrogate/mlp.hpp>

#include <Eigen/Dense>

#include <string>

namespace flextune::surrogate {

struct LmOptions {
  int max_iterations = 300;  ///< Ceres iterations, ≥ 1
  /// Stop after this many iterations without a new best validation error (≥ 1).
  int patience = 30;
  double function_tolerance = 1e-12;
  double gradient_tolerance = 1e-12;
};

struct LmSummary {
  int iterations = 0;
  std::string termination;  ///< Ceres's message, or "validation early stop"
  double final_cost = 0;    ///< ½ Σ r² on the training patterns, at the returned weights
};

/// Fits net.weights (start: their current values) to targets t of the columns of U; with
/// a non-empty validation set (Uv, tv) the weights with the lowest validation error are
/// returned (early stopping).
/// `censored` / `censored_v` hold 1 for lower-bound targets, 0 for exact ones.
LmSummary lm_fit(Mlp& net, const Eigen::MatrixXd& U, const Eigen::VectorXd& t,
                 const Eigen::ArrayXd& censored, const Eigen::MatrixXd& Uv,
                 const Eigen::VectorXd& tv, const Eigen::ArrayXd& censored_v,
                 const LmOptions& options);

/// ½ Σ r_n² with the residuals above.
double half_squared_residuals(const Mlp& net, const Eigen::MatrixXd& U, const Eigen::VectorXd& t,
                              const Eigen::ArrayXd& censored);
/// The residuals from a batch output.
Eigen::RowVectorXd residuals(const Eigen::RowVectorXd& out, const Eigen::VectorXd& t,
                             const Eigen::ArrayXd& censored);

}  // namespace flextune::surrogate
