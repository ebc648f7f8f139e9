// The closed-loop right-hand side of the flexible arm under a control law: the part of
// the simulator that runs ~10⁴ times per simulation, so it is written for speed.
//
// State layout (n = N + 1 generalised coordinates, Q = integrals of DESIGN §3):
//   y = [θ, q_1..q_N, θ̇, q̇_1..q̇_N, Q_0..Q_4]
//   Q_0 = ∫δ²eᵗ (the criterion), Q_1 = ∫δ², Q_2 = ∫tδ², Q_3 = ∫e², Q_4 = ∫t|e|
// Q_1..Q_4 are carried only when asked for: the integrator's per-step cost grows with
// the state length, and the oracle needs the criterion alone.
#pragma once

#include <flextune/control/law.hpp>
#include <flextune/plant/arm.hpp>
#include <flextune/plant/mode_shapes.hpp>
#include <flextune/sim/deadline.hpp>
#include <flextune/util/ode.hpp>

#include <array>

namespace flextune::sim {

inline constexpr int kIntegralCount = 5;
enum Integral { kWeightedDeltaSq = 0, kDeltaSq, kTimeDeltaSq, kErrorSq, kTimeAbsError };

/// Signals of the state y (θref needed for e, ė).
control::Signals signals_of(const plant::ArmModel& model, double theta_ref_rad, double t,
                            const double* y);

class ArmDynamics final : public ode::System {
 public:
  struct Limits {
    double max_abs_error_rad;     ///< divergence when |θ − θref| exceeds this
    double max_abs_deflection_m;  ///< divergence when |δ| exceeds this
    double max_abs_command_V;     ///< saturation |u| ≤ u_max (∞: none)
  };

  ArmDynamics(const plant::ArmModel& model, const control::ControlLaw& law, double theta_ref_rad,
              const Limits& limits, bool secondary_integrals);

  int size() const override { return 2 * dof_ + integral_count_; }
  int integral_count() const { return integral_count_; }
  int rhs(double t, const double* y, double* y_dot) override;
  /// Root functions: [0] error bound, [1] deflection bound, then the law's switching functions.
  int root_count() const override { return 2 + law_.switching_function_count(); }
  void roots(double t, const double* y, double* g) override;

  /// The saturated command at state y.
  double command(double t, const double* y) const;
  int dof() const { return dof_; }
  /// The run's wall-clock limit, checked in rhs() (null: none); must outlive the run.
  void set_deadline(Deadline* deadline) { deadline_ = deadline; }

 private:
  Deadline* deadline_ = nullptr;
  static constexpr int kMaxDof = plant::kMaxModes + 1;
  const plant::ArmModel& model_;
  const control::ControlLaw& law_;
  double theta_ref_rad_;
  Limits limits_;
  int dof_;
  int integral_count_;
  // Row-major copies of −M⁻¹K, −M⁻¹D and M⁻¹e₀·ku, so one evaluation is two small
  // dense mat-vecs on the stack with no allocation and no Eigen expression set-up.
  std::array<double, kMaxDof * kMaxDof> minus_minv_k_{};
  std::array<double, kMaxDof * kMaxDof> minus_minv_d_{};
  std::array<double, kMaxDof> minv_input_{};
  std::array<double, plant::kMaxModes> tip_shape_{};
};

}  // namespace flextune::sim
