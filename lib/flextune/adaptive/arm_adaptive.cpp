#include <flextune/adaptive/arm_adaptive.hpp>

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace flextune::adaptive {

LinearPlant arm_linear_plant(const plant::ArmModel& arm, ArmOutput output) {
  const int dof = arm.dof();
  const int n = 2 * dof;
  const Eigen::MatrixXd M_inv = arm.mass.inverse();
  LinearPlant p;
  p.A = Eigen::MatrixXd::Zero(n, n);
  p.A.topRightCorner(dof, dof).setIdentity();
  p.A.bottomLeftCorner(dof, dof) = -M_inv * arm.stiffness;
  p.A.bottomRightCorner(dof, dof) = -M_inv * arm.damping;
  p.B = Eigen::MatrixXd::Zero(n, 1);
  p.B.bottomRows(dof) = M_inv.col(0) * arm.params.torque_gain_N_m_per_V;
  p.C = Eigen::MatrixXd::Zero(1, n);
  if (output == ArmOutput::joint_angle) {
    p.C(0, 0) = 1.0;
  } else {
    p.C(0, 0) = arm.params.link_length_m;
    p.C.block(0, 1, 1, arm.modes()) = arm.tip_shape.transpose();
  }
  p.A.array() += 0.0;  // −M⁻¹K has −0 where K is zero; +0 turns it into 0 for the files
  p.validate();
  return p;
}

ReferenceModel smooth_step_reference(double target, double tau) {
  if (!std::isfinite(target)) {
    throw std::invalid_argument("smooth step: target must be finite");
  }
  if (!std::isfinite(tau) || tau <= 0) {
    std::ostringstream out;
    out << "smooth step: time constant " << tau << " s must be finite and positive";
    throw std::invalid_argument(out.str());
  }
  ReferenceModel r;
  r.A_M.resize(2, 2);
  r.A_M << 0.0, 1.0, -1.0 / (tau * tau), -2.0 / tau;
  r.B_M.resize(2, 1);
  r.B_M << 0.0, 1.0 / (tau * tau);
  r.C_M.resize(1, 2);
  r.C_M << 1.0, 0.0;
  r.u_M = Eigen::VectorXd::Constant(1, target);
  r.x_M0 = Eigen::VectorXd::Zero(2);
  return r;
}

AdaptiveGains default_arm_gains() {
  AdaptiveGains g;
  g.gamma_I = 400.0;
  g.H1 = Eigen::VectorXd::Constant(1, 2.0);
  g.H2 = Eigen::VectorXd::Constant(1, 1.0);
  g.K_P0 = Eigen::MatrixXd::Constant(1, 1, 0.0);
  g.Gamma_P1 = Eigen::MatrixXd::Constant(1, 1, 1e4);
  g.Gamma_D1 = Eigen::MatrixXd::Constant(1, 1, 1e4);
  g.Gamma_P2 = Eigen::MatrixXd::Constant(1, 1, 1e4);
  g.Gamma_D2 = Eigen::MatrixXd::Constant(1, 1, 1e4);
  return g;
}

ode::Options default_arm_integrator() {
  ode::Options o = AdaptiveOptions::default_integrator();
  o.method = ode::Method::arkode_erk;
  o.erk_table = "ARKODE_CASH_KARP_6_4_5";
  return o;
}

void ArmAdaptiveTask::validate() const {
  auto positive = [](double v, const char* name) {
    if (!std::isfinite(v) || v <= 0) {
      std::ostringstream out;
      out << "arm adaptive task: " << name << " = " << v << " must be finite and positive";
      throw std::invalid_argument(out.str());
    }
  };
  if (!std::isfinite(theta_ref_rad)) {
    throw std::invalid_argument("arm adaptive task: theta_ref_rad must be finite");
  }
  positive(reference_time_constant_s, "reference_time_constant_s");
  positive(t_final_s, "t_final_s");
  positive(sample_interval_s, "sample_interval_s");
  positive(max_abs_error_rad, "max_abs_error_rad");
  positive(max_abs_deflection_fraction_of_length, "max_abs_deflection_fraction_of_length");
}

ArmAdaptiveResult simulate_arm_adaptive(const plant::ArmModel& arm, const AdaptiveGains& gains,
                                        const ArmAdaptiveTask& task,
                                        const ode::Options& integrator) {
  task.validate();
  const LinearPlant plant = arm_linear_plant(arm, ArmOutput::joint_angle);
  const ReferenceModel reference =
      smooth_step_reference(task.theta_ref_rad, task.reference_time_constant_s);
  const int dof = arm.dof();
  const Eigen::VectorXd phi = arm.tip_shape;
  auto delta = [&](const Eigen::VectorXd& z) { return phi.dot(z.segment(1, arm.modes())); };

  AdaptiveOptions options;
  options.forced_case = ControlCase::A;  // collocated output θ: CB = 0 by construction
  options.t_final_s = task.t_final_s;
  options.sample_interval_s = task.sample_interval_s;
  options.integrator = integrator;
  options.quadrature = [&](double t, const Eigen::VectorXd& z) {
    const double d = delta(z);
    return d * d * std::exp(t);
  };
  const double max_delta_m = task.max_abs_deflection_fraction_of_length * arm.params.link_length_m;
  options.plant_limit = [&](double t, const Eigen::VectorXd& z) -> std::string {
    std::ostringstream out;
    out.precision(6);
    if (std::fabs(z(0) - task.theta_ref_rad) > task.max_abs_error_rad) {
      out << "diverged: |theta - theta_ref| = " << std::fabs(z(0) - task.theta_ref_rad)
          << " rad exceeds " << task.max_abs_error_rad << " at t = " << t << " s";
    } else if (std::fabs(delta(z)) > max_delta_m) {
      out << "diverged: |delta| = " << std::fabs(delta(z)) << " m exceeds " << max_delta_m
          << " at t = " << t << " s";
    }
    return out.str();
  };

  ArmAdaptiveResult r;
  r.closed_loop = simulate_adaptive(plant, reference, gains, options);
  const AdaptiveResult& cl = r.closed_loop;
  r.stable = cl.stable;
  r.reason = cl.reason;
  r.t_end_s = cl.t_end_s;
  r.criterion_m2_s = cl.quadrature;
  const AdaptiveTrajectory& tr = cl.trajectory;
  for (std::size_t k = 0; k < tr.size(); ++k) {
    const Eigen::VectorXd& z = tr.x[k];
    r.t_s.push_back(tr.t_s[k]);
    r.theta_rad.push_back(z(0));
    r.theta_dot_rad_s.push_back(z(dof));
    r.theta_model_rad.push_back(tr.y_M[k](0));
    r.u_V.push_back(tr.u[k](0));
    r.delta_m.push_back(delta(z));
    r.delta_dot_m_s.push_back(phi.dot(z.segment(dof + 1, arm.modes())));
    r.y_tip_m.push_back(arm.params.link_length_m * z(0) + delta(z));
  }
  return r;
}

}  // namespace flextune::adaptive
