// Levenberg–Marquardt training of an Mlp through Ceres (internal to the surrogate
// module: Ceres stays out of public headers). One residual per pattern, net(u_n) − t_n,
// with the analytic Jacobian from back-propagation.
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
LmSummary lm_fit(Mlp& net, const Eigen::MatrixXd& U, const Eigen::VectorXd& t,
                 const Eigen::MatrixXd& Uv, const Eigen::VectorXd& tv, const LmOptions& options);

}  // namespace flextune::surrogate
