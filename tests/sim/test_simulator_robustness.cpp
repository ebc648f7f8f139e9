// The simulator's failure modes and guarantees: divergence is a result (stable = false,
// criterion +∞, a reason), never an exception or a hang; invalid options throw
// std::invalid_argument; runs are re-entrant across threads; the relay law with an exact
// sign (root-finding on ė = 0) agrees with its smoothed form; saturation bounds u.
#include <flextune/control/law.hpp>
#include <flextune/plant/arm.hpp>
#include <flextune/sim/simulator.hpp>

#include "check.hpp"

#include <cmath>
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

int main() {
  const plant::ArmModel m = plant::build_arm(plant::ArmParams{});
  sim::SimulationOptions o;

  // Negative stiffness in the loop: diverges, detected by the angle bound.
  const sim::SimulationResult unstable = sim::simulate(m, control::PdLaw(-300, 10), o);
  CHECK(!unstable.stable);
  CHECK(std::isinf(unstable.criteria.criterion));
  CHECK(unstable.reason.find("diverged") != std::string::npos);
  CHECK(unstable.t_end_s < o.t_final_s);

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
  CHECK(exact.stable || exact.reason.find("sliding mode") != std::string::npos);
  CHECK(exact.t_end_s > 1.0);
  sim::SimulationOptions until_slide = o;
  until_slide.t_final_s = 1.0;
  const double smooth_1s =
      sim::simulate(m, control::MpidRelayLaw({600, 400, 1e4}, 1e-3), until_slide)
          .criteria.criterion;
  const double exact_1s =
      sim::simulate(m, control::MpidRelayLaw({600, 400, 1e4}, 0.0), until_slide).criteria.criterion;
  CHECK_NEAR(exact_1s, smooth_1s, 0.02, 0);

  // Saturation bounds the command.
  sim::SimulationOptions sat = o;
  sat.max_abs_command_V = 50;
  sat.time_domain_metrics = true;
  const sim::SimulationResult limited = sim::simulate(m, control::MpidLaw({600, 400, 2e5}), sat);
  CHECK(limited.stable);
  CHECK(limited.criteria.peak_abs_command_V <= 50 + 1e-12);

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
