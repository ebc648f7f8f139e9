// Case B on the shipped example (CB > 0, filtered step, constant disturbances, default
// gains): e_y → 0.
#include <flextune/adaptive/adaptive_pid.hpp>
#include <flextune/adaptive/files.hpp>

#include "check.hpp"

#include <cstdio>
#include <filesystem>

namespace fa = flextune::adaptive;
namespace fs = std::filesystem;

int main() {
  const fs::path dir = fs::path(FLEXTUNE_SOURCE_DIR) / "examples" / "adaptive";
  const fa::LinearPlant plant = fa::read_plant_file(dir / "case_b_plant.json");
  const fa::ReferenceModel reference = fa::read_reference_file(dir / "case_b_reference.json");

  fa::AdaptiveOptions options;
  options.t_final_s = 40.0;
  const fa::AdaptiveResult r = fa::simulate_adaptive(plant, reference, {}, options);
  std::fprintf(stderr, "%s\n", r.BriefReport().c_str());
  CHECK(r.stable);
  CHECK(r.control_case == fa::ControlCase::B && !r.case_forced);
  const Eigen::VectorXd& e_end = r.trajectory.e_y.back();
  CHECK(e_end.cwiseAbs().maxCoeff() < 1e-6);
  CHECK(r.max_abs_error_last_10pct < 1e-6);
  // The output settles on the reference's final value [1, −0.5].
  CHECK_NEAR(r.trajectory.y.back()(0), 1.0, 0, 1e-6);
  CHECK_NEAR(r.trajectory.y.back()(1), -0.5, 0, 1e-6);
  // Case B has no K_D1 term; the other gains converge to finite values.
  CHECK(r.final_gains.K_D1.isZero(0.0));
  const auto& tr = r.trajectory;
  const std::size_t half = tr.size() / 2;
  CHECK((tr.gains.back().K_P2 - tr.gains[half].K_P2).norm() < 1e-4);
  CHECK((tr.gains.back().K_D2 - tr.gains[half].K_D2).norm() < 1e-4);

  // The same with a sinusoidal part in u_M (the time-function form of the reference input):
  // y_M is then a filtered sinusoid; the loop stays stable and tracks it closely.
  fa::ReferenceModel driven = reference;
  driven.u_M_sin_amplitude = Eigen::Vector2d(0.5, 0.5);
  driven.u_M_sin_omega_rad_s = 0.5;
  options.t_final_s = 100.0;
  const fa::AdaptiveResult d = fa::simulate_adaptive(plant, driven, {}, options);
  std::fprintf(stderr, "driven: %s\n", d.BriefReport().c_str());
  CHECK(d.stable);
  CHECK(d.max_abs_error_last_10pct < 0.1 * d.max_abs_error);

  // Case A forced on this CB > 0 plant: the rate sensor's loop ẏ = C(Ax + Bu + d_i) with u
  // depending on ẏ is solved exactly, so the recorded ė_y is ẏ_M − C ẋ at every sample.
  {
    fa::AdaptiveOptions forced;
    forced.t_final_s = 5.0;
    forced.forced_case = fa::ControlCase::A;
    const fa::AdaptiveResult a = fa::simulate_adaptive(plant, reference, {}, forced);
    std::fprintf(stderr, "forced A: %s\n", a.BriefReport().c_str());
    CHECK(a.case_forced && a.control_case == fa::ControlCase::A);
    const fa::LinearPlant p = plant.completed();
    double worst = 0;
    for (std::size_t k = 0; k < a.trajectory.size(); k += 50) {
      const Eigen::VectorXd x_dot = p.A * a.trajectory.x[k] + p.B * a.trajectory.u[k] + p.d_i;
      const Eigen::VectorXd e_dot = a.trajectory.y_M_dot[k] - p.C * x_dot;
      worst = std::max(worst, (e_dot - a.trajectory.e_y_dot[k]).cwiseAbs().maxCoeff());
    }
    CHECK(worst < 1e-9);
  }
  return flextune_test::report();
}
