// The adaptive PID on the flexible arm (output θ), as the `compare` command calls it: the
// smooth step to θref with the shipped arm gains.
#include <flextune/adaptive/arm_adaptive.hpp>
#include <flextune/adaptive/files.hpp>

#include "check.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>

namespace fa = flextune::adaptive;
namespace fs = std::filesystem;

int main() {
  const flextune::plant::ArmModel arm = flextune::plant::build_arm({});

  // The linear plant: rigid-body mode at 0, CB = 0, CAB = ku (M⁻¹)₀₀ for output θ.
  {
    const fa::LinearPlant p = fa::arm_linear_plant(arm, fa::ArmOutput::joint_angle);
    CHECK(p.states() == 2 * arm.dof() && p.inputs() == 1);
    CHECK((p.C * p.B).isZero(0.0));
    CHECK((p.C * p.A * p.B)(0, 0) > 0.0);
    Eigen::EigenSolver<Eigen::MatrixXd> eig(p.A);
    CHECK(eig.eigenvalues().cwiseAbs().minCoeff() < 1e-9);  // free hub: θ is not restored
    // The tip output, by its physics rather than by its formula: a rigid rotation by
    // 1 rad moves the tip by L, and the beam's first mode moves it too (the tip is the
    // deflection's largest point: a mode shape that does not reach the tip is wrong).
    const fa::LinearPlant tip = fa::arm_linear_plant(arm, fa::ArmOutput::tip_position);
    Eigen::VectorXd rotation = Eigen::VectorXd::Zero(p.states());
    rotation(0) = 1.0;
    CHECK_NEAR((tip.C * rotation)(0), arm.params.link_length_m, 1e-15, 0);
    CHECK_NEAR((p.C * rotation)(0), 1.0, 1e-15, 0);
    CHECK((p.A * rotation).isZero(1e-12));  // free hub: a rotated arm at rest stays there
  }
  // The reference: y_M(t) = θref (1 − (1 + t/τ) e^{−t/τ}).
  fa::ArmAdaptiveTask task;
  const fa::ArmAdaptiveResult r = fa::simulate_arm_adaptive(arm, fa::default_arm_gains(), task);
  std::fprintf(stderr, "%s\ncriterion %.8g m^2 s\n", r.closed_loop.BriefReport().c_str(),
               r.criterion_m2_s);
  CHECK(r.stable);
  CHECK(r.t_s.size() == 10001);
  for (std::size_t k = 0; k < r.t_s.size(); k += 500) {
    const double t = r.t_s[k], tau = task.reference_time_constant_s;
    CHECK_NEAR(r.theta_model_rad[k], task.theta_ref_rad * (1 - (1 + t / tau) * std::exp(-t / tau)),
               1e-6, 1e-9);
  }
  // It tracks: final error and the largest deviation from the model are small.
  CHECK(std::fabs(task.theta_ref_rad - r.theta_rad.back()) < 1e-3);
  CHECK(r.closed_loop.max_abs_error < 0.2 * task.theta_ref_rad);  // measured: 0.06 rad
  // The quadrature criterion agrees with the trapezoid rule on the 1 ms samples.
  double trapezoid = 0;
  for (std::size_t k = 1; k < r.t_s.size(); ++k) {
    const double f0 = r.delta_m[k - 1] * r.delta_m[k - 1] * std::exp(r.t_s[k - 1]);
    const double f1 = r.delta_m[k] * r.delta_m[k] * std::exp(r.t_s[k]);
    trapezoid += 0.5 * (f0 + f1) * (r.t_s[k] - r.t_s[k - 1]);
  }
  CHECK_NEAR(r.criterion_m2_s, trapezoid, 1e-3, 0);
  CHECK(r.criterion_m2_s > 0 && std::isfinite(r.criterion_m2_s));
  // At rest at the end the beam is straight: δ ≈ 0 and the tip is at L θref (no gravity).
  std::fprintf(stderr, "t = 10 s: delta %.3e m, y_tip %.9f m, L theta_ref %.9f m\n",
               r.delta_m.back(), r.y_tip_m.back(), arm.params.link_length_m * task.theta_ref_rad);
  CHECK(std::fabs(r.delta_m.back()) < 2e-5);  // measured 6.8e-6
  CHECK_NEAR(r.y_tip_m.back(), arm.params.link_length_m * task.theta_ref_rad, 0, 3e-5);  // 8e-6
  // While the hub accelerates forward (the first 0.2 s: u > 0, θ̇ rising) the beam lags
  // behind it: δ < 0, and the tip is behind the rigid-arm position L θ.
  {
    int lagging = 0, samples = 0;
    for (std::size_t k = 20; k <= 200; k += 20, ++samples) {
      if (r.delta_m[k] < 0 && r.y_tip_m[k] < arm.params.link_length_m * r.theta_rad[k]) ++lagging;
    }
    CHECK(lagging == samples);
  }
  // The shipped gains file holds the same gains.
  const fs::path dir = fs::path(FLEXTUNE_SOURCE_DIR) / "examples" / "adaptive";
  const fa::ArmAdaptiveResult from_file =
      fa::simulate_arm_adaptive(arm, fa::read_gains_file(dir / "arm_gains.json"), task);
  CHECK_NEAR(from_file.criterion_m2_s, r.criterion_m2_s, 1e-12, 0);

  // The divergence bounds of DESIGN §3 end the run with a reason (here a bound on
  // |θ − θref| too tight for any controller: it is exceeded at t = 0).
  {
    fa::ArmAdaptiveTask tight = task;
    tight.max_abs_error_rad = 1e-3;
    const fa::ArmAdaptiveResult w = fa::simulate_arm_adaptive(arm, fa::default_arm_gains(), tight);
    CHECK(!w.stable);
    CHECK(w.reason.find("|theta - theta_ref|") != std::string::npos);
    CHECK(std::isinf(w.criterion_m2_s));
    CHECK(w.t_end_s == 0.0);
  }
  // Misuse throws.
  task.reference_time_constant_s = 0.0;
  CHECK_THROWS_WITH(fa::simulate_arm_adaptive(arm, fa::default_arm_gains(), task),
                    "reference_time_constant_s = 0 must be finite and positive");
  return flextune_test::report();
}
