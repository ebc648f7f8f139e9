#include <flextune/sim/arm_dynamics.hpp>

#include <cmath>

namespace flextune::sim {

control::Signals signals_of(const plant::ArmModel& model, double theta_ref_rad, double t,
                            const double* y) {
  const int n = model.dof();
  control::Signals s;
  s.t_s = t;
  s.theta_rad = y[0];
  s.theta_dot_rad_s = y[n];
  s.e_rad = theta_ref_rad - y[0];
  s.e_dot_rad_s = -y[n];
  double delta = 0, delta_dot = 0;
  for (int i = 0; i < model.modes(); ++i) {
    delta += model.tip_shape(i) * y[1 + i];
    delta_dot += model.tip_shape(i) * y[n + 1 + i];
  }
  s.delta_m = delta;
  s.delta_dot_m_s = delta_dot;
  return s;
}

ArmDynamics::ArmDynamics(const plant::ArmModel& model, const control::ControlLaw& law,
                         double theta_ref_rad, const Limits& limits, bool secondary_integrals)
    : model_(model),
      law_(law),
      theta_ref_rad_(theta_ref_rad),
      limits_(limits),
      dof_(model.dof()),
      integral_count_(secondary_integrals ? kIntegralCount : 1) {
  const Eigen::LDLT<Eigen::MatrixXd> mass(model.mass);
  const Eigen::MatrixXd minv_k = mass.solve(model.stiffness);
  const Eigen::MatrixXd minv_d = mass.solve(model.damping);
  const Eigen::VectorXd minv_e0 = mass.solve(Eigen::VectorXd::Unit(dof_, 0));
  for (int r = 0; r < dof_; ++r) {
    for (int c = 0; c < dof_; ++c) {
      minus_minv_k_[r * kMaxDof + c] = -minv_k(r, c);
      minus_minv_d_[r * kMaxDof + c] = -minv_d(r, c);
    }
    minv_input_[r] = minv_e0(r) * model.params.torque_gain_N_m_per_V;
  }
  for (int i = 0; i < model.modes(); ++i) tip_shape_[i] = model.tip_shape(i);
}

double ArmDynamics::command(double t, const double* y) const {
  const double u = law_.command(signals_of(model_, theta_ref_rad_, t, y));
  const double u_max = limits_.max_abs_command_V;
  return u > u_max ? u_max : (u < -u_max ? -u_max : u);
}

int ArmDynamics::rhs(double t, const double* y, double* y_dot) {
  // Fatal (< 0): the solver stops at once; run_sundials tells it from a solver failure.
  if (deadline_ != nullptr && deadline_->passed()) return -1;
  const int n = dof_;
  const double* x = y;
  const double* v = y + n;
  control::Signals s;
  s.t_s = t;
  s.theta_rad = x[0];
  s.theta_dot_rad_s = v[0];
  s.e_rad = theta_ref_rad_ - x[0];
  s.e_dot_rad_s = -v[0];
  double delta = 0, delta_dot = 0;
  for (int i = 0; i < n - 1; ++i) {
    delta += tip_shape_[i] * x[1 + i];
    delta_dot += tip_shape_[i] * v[1 + i];
  }
  s.delta_m = delta;
  s.delta_dot_m_s = delta_dot;
  double u = law_.command(s);
  if (!std::isfinite(u)) return 1;  // recoverable: CVODE/ARKODE retry with a smaller step
  const double u_max = limits_.max_abs_command_V;
  u = u > u_max ? u_max : (u < -u_max ? -u_max : u);

  for (int r = 0; r < n; ++r) {
    y_dot[r] = v[r];
    double acc = minv_input_[r] * u;
    const double* k_row = &minus_minv_k_[r * kMaxDof];
    const double* d_row = &minus_minv_d_[r * kMaxDof];
    for (int c = 0; c < n; ++c) acc += k_row[c] * x[c] + d_row[c] * v[c];
    y_dot[n + r] = acc;
  }
  const double delta_sq = delta * delta, e = s.e_rad;
  double* q_dot = y_dot + 2 * n;
  q_dot[kWeightedDeltaSq] = delta_sq * std::exp(t);
  if (integral_count_ == 1) return 0;
  q_dot[kDeltaSq] = delta_sq;
  q_dot[kTimeDeltaSq] = t * delta_sq;
  q_dot[kErrorSq] = e * e;
  q_dot[kTimeAbsError] = t * std::fabs(e);
  return 0;
}

void ArmDynamics::roots(double t, const double* y, double* g) {
  const control::Signals s = signals_of(model_, theta_ref_rad_, t, y);
  g[0] = limits_.max_abs_error_rad - std::fabs(s.e_rad);
  g[1] = limits_.max_abs_deflection_m - std::fabs(s.delta_m);
  if (law_.switching_function_count() > 0) law_.switching_functions(s, g + 2);
}

}  // namespace flextune::sim
