// Single-link flexible arm, assumed-modes model (DESIGN §1).
// Generalised coordinates x = [θ, q_1..q_N]; M ẍ + D ẋ + K x = [ku·u, 0, …, 0]ᵀ.
#pragma once

#include <Eigen/Dense>
#include <string>
#include <vector>

namespace flextune::plant {

/// Physical parameters with the DESIGN §1 "lab arm" defaults. SI units throughout.
/// The JSON/CLI names are the DESIGN symbols given in each comment, with the ranges
/// validate() accepts (arm.cpp says why).
struct ArmParams {
  double link_length_m = 0.7;            ///< L     in [1e-3, 100]
  double flexural_rigidity_N_m2 = 6.3;   ///< EI    in [1e-6, 1e9]
  double mass_per_length_kg_m = 0.324;   ///< rho   in [1e-6, 1e4]
  double hub_inertia_kg_m2 = 2.0;        ///< Jh    in [1e-9, 1e6]
  double hub_damping_N_m_s = 3.0;        ///< bv    in [0, 1e6]
  double torque_gain_N_m_per_V = 0.035;  ///< ku    in [1e-9, 1e4]
  double payload_mass_kg = 0.5;          ///< Mt    in [0, 1e4]
  double payload_inertia_kg_m2 = 0.0;    ///< Jt    in [0, 1e6]
  double modal_damping_ratio = 0.005;    ///< zeta  in [0, 1)
  int modes = 2;                         ///< N     in 1..5

  /// Empty when valid; otherwise names the offending field, its value and the rule.
  std::string validation_error() const;
  /// Throws std::invalid_argument with validation_error() when invalid.
  void validate() const;
};

/// The assembled linear model of an arm. Built once per parameter set; immutable.
struct ArmModel {
  ArmParams params;
  Eigen::MatrixXd mass;       ///< M, (N+1)×(N+1), symmetric positive definite
  Eigen::MatrixXd stiffness;  ///< K
  Eigen::MatrixXd damping;    ///< D
  Eigen::VectorXd tip_shape;  ///< φ_i(1): δ = tip_shapeᵀ q
  /// √eig(M_qq⁻¹ K_qq): the flexible block with the hub locked, ascending, rad/s.
  Eigen::VectorXd clamped_hub_frequencies_rad_s;

  int modes() const { return params.modes; }
  int dof() const { return params.modes + 1; }

  /// Kinetic + potential energy ½ẋᵀMẋ + ½xᵀKx, J.
  double energy(const Eigen::VectorXd& x, const Eigen::VectorXd& x_dot) const;
};

/// Validates the parameters and assembles M, K, D (throws std::invalid_argument).
ArmModel build_arm(const ArmParams& params);

/// First `count` natural frequencies (rad/s) of the exact clamped–free Euler–Bernoulli
/// beam carrying the tip payload (mass Mt and rotary inertia Jt), from the roots of its
/// frequency equation. With Jt = 0 this is DESIGN §1's
///   1 + cos b cosh b + (Mt/ρL) b (cos b sinh b − sin b cosh b) = 0,  ω = (b/L)² √(EI/ρ).
std::vector<double> exact_clamped_tip_mass_frequencies(const ArmParams& params, int count);

}  // namespace flextune::plant
