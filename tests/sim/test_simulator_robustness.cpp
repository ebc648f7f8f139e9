// The simulator's failure modes and guarantees: divergence is a result (stable = false,
// criterion +∞, a reason), never an exception or a hang; invalid options throw
// std::invalid_argument; runs are re-entrant across threads; the relay law with an exact
// sign (root-finding on ė = 0) agrees with its smoothed form; saturation acts on the
// dynamics (against an independent integration of the saturated phase).
#include <flextune/control/law.hpp>
#include <flextune/plant/arm.hpp>
#include <flextune/sim/simulator.hpp>

#include "check.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <thread>

using namespace flextune;

class NanLaw final : public control::ControlLaw {
 public:
  double command(const control::Signals& s) const override {
    return s.t_s > 1.0 ? std::numeric_limits<double>::quiet_NaN() : 0.0;
  }
  std::string name() const override { return "nan"; }
};

class ThrowingLaw final : public control::ControlLaw {
 public:
  double command(const control::Signals& s) const override {
    if (s.t_s > 0.5) throw std::runtime_error("law failed on purpose");
    return 0.0;
  }
  std::string name() const override { return "throwing"; }
};

// θ(t) on the grid k·dt, k < count, of the arm at rest at t = 0 driven by a constant hub
// torque (N m), integrated by classical RK4 with 100 steps per grid interval.
std::vector<double> constant_torque_theta(const plant::ArmModel& m, double torque_N_m, double dt,
                                          std::size_t count) {
  const int n = m.dof();
  const Eigen::MatrixXd minv = m.mass.inverse();
  Eigen::VectorXd force = Eigen::VectorXd::Zero(n);
  force(0) = torque_N_m;
  auto f = [&](const Eigen::VectorXd& z) {
    Eigen::VectorXd dz(2 * n);
    dz.head(n) = z.tail(n);
    dz.tail(n) = minv * (force - m.stiffness * z.head(n) - m.damping * z.tail(n));
    return dz;
  };
  Eigen::VectorXd z = Eigen::VectorXd::Zero(2 * n);
  std::vector<double> theta{0.0};
  const int substeps = 100;
  const double h = dt / substeps;
  while (theta.size() < count) {
    for (int s = 0; s < substeps; ++s) {
      const Eigen::VectorXd k1 = f(z), k2 = f(z + 0.5 * h * k1), k3 = f(z + 0.5 * h * k2),
                            k4 = f(z + h * k3);
      z += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    }
    theta.push_back(z(0));
  }
  return theta;
}

// A law clamped by itself, so the simulator's own saturation is not involved.
class SaturatedLaw final : public control::ControlLaw {
 public:
  SaturatedLaw(const control::ControlLaw& inner, double u_max_V) : inner_(inner), u_max_(u_max_V) {}
  double command(const control::Signals& s) const override {
    return std::clamp(inner_.command(s), -u_max_, u_max_);
  }
  std::string name() const override { return "saturated"; }

 private:
  const control::ControlLaw& inner_;
  double u_max_;
};

int main() {
  const plant::ArmModel m = plant::build_arm(plant::ArmParams{});
  sim::SimulationOptions o;

  // Negative stiffness in the loop: diverges, detected by the angle bound.
  const sim::SimulationResult unstable = sim::simulate(m, control::PdLaw(-300, 10), o);
  CHECK(!unstable.stable);
  CHECK(std::isinf(unstable.criteria.criterion));
  CHECK(unstable.reason.find("diverged") != std::string::npos);
  CHECK(unstable.t_end_s < o.t_final_s);
  // By the angle bound (the joint runs away; the beam stays far inside |δ| ≤ L/2).
  CHECK(unstable.reason.find("|theta - theta_ref| exceeded its bound") != std::string::npos);
  // A tighter bound ends the same run earlier, and a looser one later.
  {
    sim::SimulationOptions tight = o, loose = o;
    tight.max_abs_error_rad = 1.0;
    loose.max_abs_error_rad = 6.0;
    const double t_tight = sim::simulate(m, control::PdLaw(-300, 10), tight).t_end_s;
    const double t_loose = sim::simulate(m, control::PdLaw(-300, 10), loose).t_end_s;
    std::printf("Kp = -300 diverges: |e| > 1 rad at %.4f s, > pi at %.4f s, > 6 rad at %.4f s\n",
                t_tight, unstable.t_end_s, t_loose);
    CHECK(t_tight < unstable.t_end_s && unstable.t_end_s < t_loose);
  }

  // A law that returns NaN: a solver failure reported as a result.
  const sim::SimulationResult nan = sim::simulate(m, NanLaw{}, o);
  CHECK(!nan.stable);
  CHECK(std::isinf(nan.criteria.criterion));
  CHECK(!nan.reason.empty());

  // An exception from a user's law crosses the C integrator safely and reaches us.
  CHECK_THROWS_WITH(sim::simulate(m, ThrowingLaw{}, o), "law failed on purpose");

  // Misuse.
  sim::SimulationOptions bad = o;
  bad.theta_ref_rad = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(sim::simulate(m, control::PdLaw(1, 1), bad), "theta_ref_rad");
  bad = o;
  bad.t_final_s = -1;
  CHECK_THROWS_WITH(sim::simulate(m, control::PdLaw(1, 1), bad), "t_final_s");
  bad = o;
  bad.initial_positions = {1.0};
  CHECK_THROWS_WITH(sim::simulate(m, control::PdLaw(1, 1), bad), "initial_positions");
  CHECK_THROWS_WITH(control::make_law("pid", {}), "unknown control law 'pid'");
  CHECK_THROWS_WITH(control::MpidLaw({std::numeric_limits<double>::quiet_NaN(), 1, 1}), "Kp");

  // Re-entrant: the same runs in four threads give bit-identical results.
  const double kvcs[4] = {0, 1e5, 4e5, 9e5};
  double serial[4], parallel[4];
  for (int i = 0; i < 4; ++i) {
    serial[i] = sim::simulate(m, control::MpidLaw({600, 400, kvcs[i]}), o).criteria.criterion;
  }
  std::vector<std::thread> threads;
  for (int i = 0; i < 4; ++i) {
    threads.emplace_back([&, i] {
      parallel[i] = sim::simulate(m, control::MpidLaw({600, 400, kvcs[i]}), o).criteria.criterion;
    });
  }
  for (auto& t : threads) t.join();
  for (int i = 0; i < 4; ++i) CHECK(serial[i] == parallel[i]);

  // mpid-relay with an exact sign (root-finding on ė = 0): on this arm the switching
  // surface attracts (a sliding mode), which must end the run with that reason rather
  // than hang in ever closer crossings. Before it starts, both forms agree.
  const sim::SimulationResult exact =
      sim::simulate(m, control::MpidRelayLaw({600, 400, 1e4}, 0.0), o);
  CHECK(!exact.stable);
  CHECK(exact.reason.find("sliding mode") != std::string::npos);
  CHECK(exact.t_end_s > 1.0);
  sim::SimulationOptions until_slide = o;
  until_slide.t_final_s = 1.0;
  const double smooth_1s =
      sim::simulate(m, control::MpidRelayLaw({600, 400, 1e4}, 1e-3), until_slide)
          .criteria.criterion;
  const double exact_1s =
      sim::simulate(m, control::MpidRelayLaw({600, 400, 1e4}, 0.0), until_slide).criteria.criterion;
  CHECK_NEAR(exact_1s, smooth_1s, 0.02, 0);

  // Saturation acts on the dynamics, not only on the reported command. While |u| is
  // saturated the arm is a linear system driven by the constant torque ku·u_max from rest,
  // M ẍ + D ẋ + K x = e₀ ku u_max, which the test integrates itself (classical RK4, fixed
  // step) from the model's matrices: the simulator's θ must follow that solution, and not
  // the unsaturated one. The same run with the clamp written into the law instead of the
  // options gives the same trajectory.
  {
    const double u_max_V = 50;
    sim::SimulationOptions sat = o;
    sat.max_abs_command_V = u_max_V;
    sat.time_domain_metrics = true;
    sat.sample_interval_s = 1e-3;
    const control::MpidLaw mpid({600, 400, 2e5});
    const sim::SimulationResult limited = sim::simulate(m, mpid, sat);
    CHECK(limited.stable);
    CHECK(limited.criteria.peak_abs_command_V <= u_max_V + 1e-12);
    // The first samples where the law asks for more than u_max (u(0) = Kp θref = 251 V).
    const sim::Trajectory& tr = limited.trajectory;
    std::size_t saturated = 0;
    while (saturated < tr.size() && std::fabs(tr.u_V[saturated]) == u_max_V) ++saturated;
    std::printf("saturated at u_max = %g V for the first %zu ms\n", u_max_V, saturated);
    CHECK(saturated >= 500);  // measured: 608 ms at u_max = 50 V
    const std::vector<double> theta_rk4 =
        constant_torque_theta(m, m.params.torque_gain_N_m_per_V * u_max_V, 1e-3, saturated);
    const std::vector<double> theta_free = constant_torque_theta(
        m, m.params.torque_gain_N_m_per_V * 600 * o.theta_ref_rad, 1e-3, saturated);
    double worst = 0;
    for (std::size_t k = 1; k < saturated; ++k) {
      worst = std::max(worst, std::fabs(tr.theta_rad[k] - theta_rk4[k]) / theta_rk4[k]);
    }
    std::printf("saturated phase: max relative |theta - theta_rk4| = %.2e\n", worst);
    // Measured 2.6e-8 (the simulator's rtol is 1e-8); the unsaturated torque gives 400 %.
    CHECK(worst <= 1e-7);
    CHECK(std::fabs(theta_free[saturated - 1] - theta_rk4[saturated - 1]) >
          1.0 * theta_rk4[saturated - 1]);

    // The clamp in the law instead of the options: the same motion throughout. A user's
    // law runs on SUNDIALS, so the options' clamp is compared on the same integrator.
    sim::SimulationOptions unlimited = sat;
    unlimited.max_abs_command_V = std::numeric_limits<double>::infinity();
    unlimited.integrator = unlimited.integrator.sundials_equivalent();
    const sim::SimulationResult by_law = sim::simulate(m, SaturatedLaw(mpid, u_max_V), unlimited);
    sim::SimulationOptions sat_sundials = sat;
    sat_sundials.integrator = unlimited.integrator;
    const sim::SimulationResult limited_sundials = sim::simulate(m, mpid, sat_sundials);
    CHECK(by_law.trajectory.size() == tr.size());
    const sim::Trajectory& ts = limited_sundials.trajectory;
    for (std::size_t k = 0; k < ts.size() && k < by_law.trajectory.size(); k += 250) {
      CHECK_NEAR(ts.theta_rad[k], by_law.trajectory.theta_rad[k], 1e-7, 1e-10);
      CHECK_NEAR(ts.delta_m[k], by_law.trajectory.delta_m[k], 1e-5, 1e-9);
    }
    CHECK_NEAR(limited.criteria.criterion, by_law.criteria.criterion, 1e-6, 0);
    // …and saturation changes the answer: u_max = 50 V is not a no-op on this task.
    const double c_unlimited = sim::simulate(m, mpid, o).criteria.criterion;
    CHECK(std::fabs(limited.criteria.criterion - c_unlimited) > 0.1 * c_unlimited);
  }

  // Every supported number of modes runs and stays stable on the default task.
  for (int n = 1; n <= 5; ++n) {
    plant::ArmParams p;
    p.modes = n;
    const sim::SimulationResult r =
        sim::simulate(plant::build_arm(p), control::MpidLaw({600, 400, 2e5}), o);
    CHECK(r.stable);
    CHECK(r.criteria.criterion > 0 && std::isfinite(r.criteria.criterion));
  }
  return flextune_test::report();
}
