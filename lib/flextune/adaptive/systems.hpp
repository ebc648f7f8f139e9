// The plant and the reference model of the adaptive PID (DESIGN §7), as plain data with
// validation. Both are linear time-invariant; the plant is square (m inputs, m outputs).
//
//   plant      ẋ = A x + B u + d_i,   y = C x + d_o,   x(0) = x0
//   reference  ẋ_M = A_M x_M + B_M u_M(t),   y_M = C_M x_M,   x_M(0) = x_M0
//
// u_M(t) = u_M + a ∘ sin(ω t + φ): a constant vector plus an optional sinusoid (a, φ per
// input, one ω), so a filtered step and a driven oscillation are both expressible. An
// autonomous oscillator (A_M with eigenvalues ±jω, u_M = 0) is the other way to ask for a
// sinusoid, and the one the chapter's theory covers (see assumptions.hpp, Assumption 2).
#pragma once

#include <Eigen/Dense>

#include <string>

namespace flextune::adaptive {

struct LinearPlant {
  Eigen::MatrixXd A;    ///< n×n
  Eigen::MatrixXd B;    ///< n×m
  Eigen::MatrixXd C;    ///< m×n
  Eigen::VectorXd d_i;  ///< n, input-side constant disturbance; empty means zero
  Eigen::VectorXd d_o;  ///< m, output-side constant disturbance; empty means zero
  Eigen::VectorXd x0;   ///< n, initial state; empty means zero

  int states() const { return static_cast<int>(A.rows()); }
  int inputs() const { return static_cast<int>(B.cols()); }
  int outputs() const { return static_cast<int>(C.rows()); }

  /// Throws std::invalid_argument naming the matrix and the sizes when A is not square,
  /// B or C do not fit A, the system is not square (C.rows() ≠ B.cols()), a vector has
  /// the wrong length, or any entry is not finite.
  void validate() const;
  /// The same plant with empty vectors replaced by zeros of the right length (validated).
  LinearPlant completed() const;
};

struct ReferenceModel {
  Eigen::MatrixXd A_M;  ///< n_M×n_M
  Eigen::MatrixXd B_M;  ///< n_M×p
  Eigen::MatrixXd C_M;  ///< m×n_M (m = the plant's outputs)
  Eigen::VectorXd u_M;  ///< p, constant input; empty means zero
  /// Optional sinusoidal part of u_M: amplitude per input (empty: none), one angular
  /// frequency (rad/s, ≥ 0) and a phase per input (empty: zero).
  Eigen::VectorXd u_M_sin_amplitude;
  double u_M_sin_omega_rad_s = 0.0;
  Eigen::VectorXd u_M_sin_phase_rad;
  Eigen::VectorXd x_M0;  ///< n_M; empty means zero

  int states() const { return static_cast<int>(A_M.rows()); }
  int inputs() const { return static_cast<int>(B_M.cols()); }
  int outputs() const { return static_cast<int>(C_M.rows()); }

  /// u_M(t) (call on a completed() model).
  Eigen::VectorXd input(double t_s) const;

  /// Throws std::invalid_argument naming the matrix and sizes (as LinearPlant::validate).
  /// `plant_outputs` ≥ 0 also requires C_M to have that many rows.
  void validate(int plant_outputs = -1) const;
  ReferenceModel completed(int plant_outputs = -1) const;
};

/// "4x3": a matrix's size for messages.
std::string size_text(const Eigen::MatrixXd& m);

/// Throws std::invalid_argument "<what>: <name>(i,j) = nan is not finite" on the first
/// non-finite entry (indices 0-based, as in the JSON arrays).
void require_finite(const Eigen::MatrixXd& m, const std::string& name, const std::string& what);

}  // namespace flextune::adaptive
