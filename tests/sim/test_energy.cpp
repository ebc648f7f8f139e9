// Energy checks of the arm model and integrator:
//  - ζ = 0, bv = 0, u ≡ 0, initial deflection: ½ẋᵀMẋ + ½xᵀKx constant to 1e-6 over 10 s;
//  - with damping and PD regulating to θref = 0, the energy including the controller's
//    virtual spring ½ ku Kp θ² is non-increasing (its rate is −ẋᵀDẋ − ku Kd θ̇² ≤ 0).
#include <flextune/control/law.hpp>
#include <flextune/plant/arm.hpp>
#include <flextune/sim/simulator.hpp>

#include "check.hpp"

#include <cmath>
#include <cstdio>

using namespace flextune;

// A user-defined law through the public interface: no actuation at all.
class ZeroLaw final : public control::ControlLaw {
 public:
  double command(const control::Signals&) const override { return 0.0; }
  std::string name() const override { return "zero"; }
};

Eigen::VectorXd as_vector(const std::vector<double>& v) {
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

int main() {
  plant::ArmParams p;
  p.modal_damping_ratio = 0;
  p.hub_damping_N_m_s = 0;
  for (int modes : {2, 3}) {
    p.modes = modes;
    const plant::ArmModel m = plant::build_arm(p);
    sim::SimulationOptions o;
    o.theta_ref_rad = 0;
    o.initial_positions.assign(m.dof(), 0.0);
    o.initial_positions[1] = 0.01;  // 1 cm of the first mode shape's amplitude
    o.sample_interval_s = 0.01;
    o.integrator = o.integrator.tightened(100);
    const sim::SimulationResult r = sim::simulate(m, ZeroLaw{}, o);
    CHECK(r.stable);
    const auto& tr = r.trajectory;
    const double e0 = m.energy(as_vector(tr.positions[0]), as_vector(tr.rates[0]));
    CHECK(e0 > 0);
    double worst = 0;
    for (std::size_t i = 0; i < tr.size(); ++i) {
      const double e = m.energy(as_vector(tr.positions[i]), as_vector(tr.rates[i]));
      worst = std::max(worst, std::fabs(e / e0 - 1));
    }
    std::printf("N=%d undamped, unforced: max relative energy drift %.2e over %zu samples\n", modes,
                worst, tr.size());
    CHECK(worst < 1e-6);
    CHECK(tr.t_s.back() == 10.0);
  }

  // Damped, PD regulating to 0 from an initial deflection.
  p = {};
  const plant::ArmModel m = plant::build_arm(p);
  const double kp = 600, kd = 400;
  control::PdLaw pd(kp, kd);
  sim::SimulationOptions o;
  o.theta_ref_rad = 0;
  o.initial_positions = {0.0, 0.01, 0.0};
  o.sample_interval_s = 0.005;
  const sim::SimulationResult r = sim::simulate(m, pd, o);
  CHECK(r.stable);
  double previous = 1e300;
  int increases = 0;
  const double ku = p.torque_gain_N_m_per_V;
  for (std::size_t i = 0; i < r.trajectory.size(); ++i) {
    const double theta = r.trajectory.positions[i][0];
    const double e =
        m.energy(as_vector(r.trajectory.positions[i]), as_vector(r.trajectory.rates[i])) +
        0.5 * ku * kp * theta * theta;
    // Allow integration noise far below the decrease per sample.
    if (e > previous * (1 + 1e-9) + 1e-15) ++increases;
    previous = e;
  }
  std::printf("damped PD: final energy %.3e J, %d increases\n", previous, increases);
  CHECK(increases == 0);
  CHECK(previous < 1e-3 * m.energy(as_vector(o.initial_positions), Eigen::VectorXd::Zero(3)));
  return flextune_test::report();
}
