// The control laws (DESIGN §2) on hand-computed states: each command, the sign
// conventions (e = θref − θ, ė = −θ̇, δ's sign through |δ|δ̇), the relay's smoothing
// and exact sign, the switching function, and misuse. Saturation is not the law's job:
// it is applied by the simulator (see tests/sim/test_simulator_robustness).
#include <flextune/control/law.hpp>

#include "check.hpp"

#include <cmath>
#include <limits>

using namespace flextune::control;

namespace {

Signals state(double e, double e_dot, double delta, double delta_dot) {
  Signals s;
  s.t_s = 1.25;
  s.e_rad = e;
  s.e_dot_rad_s = e_dot;
  s.theta_rad = 0.4 - e;  // θref = 0.4 rad
  s.theta_dot_rad_s = -e_dot;
  s.delta_m = delta;
  s.delta_dot_m_s = delta_dot;
  return s;
}

}  // namespace

int main() {
  const Gains g{600, 400, 2e5};
  // PD: u = Kp e + Kd ė. e = 0.1, ė = −0.5: 60 − 200 = −140 V.
  {
    const PdLaw pd(600, 400);
    CHECK_NEAR(pd.command(state(0.1, -0.5, 0.02, 0.3)), -140.0, 1e-15, 0);
    CHECK_NEAR(pd.command(state(0.4, 0, 0, 0)), 240.0, 1e-15, 0);  // at rest at θ = 0
    CHECK(pd.command(state(0, 0, 0.05, 1.0)) == 0.0);              // blind to the beam
    CHECK(pd.name() == "pd");
    CHECK(pd.switching_function_count() == 0);
  }
  // MPID: u = Kp e + Kd ė + Kvc |δ| δ̇.
  {
    const MpidLaw mpid(g);
    // δ = 0.02 m, δ̇ = 0.3 m/s: 2e5 · 0.02 · 0.3 = 1200 V on top of −140 V.
    CHECK_NEAR(mpid.command(state(0.1, -0.5, 0.02, 0.3)), 1060.0, 1e-14, 0);
    // δ negative: |δ| keeps the sign of δ̇ (−0.02 gives the same 1200 V).
    CHECK_NEAR(mpid.command(state(0.1, -0.5, -0.02, 0.3)), 1060.0, 1e-14, 0);
    // δ̇ negative: the term changes sign: −140 − 1200.
    CHECK_NEAR(mpid.command(state(0.1, -0.5, 0.02, -0.3)), -1340.0, 1e-14, 0);
    // Kvc = 0 is PD.
    const MpidLaw no_kvc({600, 400, 0});
    CHECK(no_kvc.command(state(0.1, -0.5, 0.02, 0.3)) ==
          PdLaw(600, 400).command(state(0.1, -0.5, 0.02, 0.3)));
    // Odd in the state (the θref → −θref symmetry of the step task relies on it).
    CHECK_NEAR(mpid.command(state(-0.1, 0.5, -0.02, -0.3)), -1060.0, 1e-14, 0);
    CHECK(mpid.name() == "mpid");
  }
  // MPID relay: u = Kp e + Kd ė + Kvc sgn(ė) |δ δ̇|, sgn ≈ tanh(ė/ε).
  {
    const MpidRelayLaw smooth(g, 1e-3);
    // ė = −0.5 ≫ ε: sgn = −1 to rounding: −140 − 1200.
    CHECK_NEAR(smooth.command(state(0.1, -0.5, 0.02, 0.3)), -1340.0, 1e-14, 0);
    // ė = 5e-4 = ε/2: tanh(0.5) = 0.46211715726000974.
    CHECK_NEAR(smooth.command(state(0.1, 5e-4, 0.02, 0.3)),
               60.0 + 400 * 5e-4 + 1200 * 0.46211715726000974, 1e-14, 0);
    CHECK(smooth.switching_function_count() == 0);
    const MpidRelayLaw exact(g, 0.0);
    CHECK_NEAR(exact.command(state(0.1, 5e-4, 0.02, 0.3)), 60.0 + 0.2 + 1200, 1e-14, 0);
    CHECK_NEAR(exact.command(state(0.1, -5e-4, -0.02, 0.3)), 60.0 - 0.2 - 1200, 1e-14, 0);
    CHECK(exact.command(state(0.1, 0.0, 0.02, 0.3)) == 60.0);  // sgn(0) = 0
    CHECK(exact.switching_function_count() == 1);
    double g0 = 0;
    exact.switching_functions(state(0.1, -0.7, 0.02, 0.3), &g0);
    CHECK(g0 == -0.7);  // the switching surface is ė = 0
  }
  // make_law builds what it names, with the gains given.
  {
    CHECK(make_law("pd", g)->command(state(0.1, -0.5, 0.02, 0.3)) == -140.0);
    CHECK_NEAR(make_law("mpid", g)->command(state(0.1, -0.5, 0.02, 0.3)), 1060.0, 1e-14, 0);
    CHECK_NEAR(make_law("mpid-relay", g, 0.0)->command(state(0.1, 5e-4, 0.02, 0.3)), 1260.2, 1e-14,
               0);
    CHECK(law_names() == std::vector<std::string>({"pd", "mpid", "mpid-relay"}));
  }
  // Misuse names the gain and the value.
  {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const double inf = std::numeric_limits<double>::infinity();
    CHECK_THROWS_WITH(PdLaw(nan, 1), "Kp");
    CHECK_THROWS_WITH(PdLaw(1, inf), "Kd");
    CHECK_THROWS_WITH(MpidLaw({1, 1, inf}), "Kvc");
    CHECK_THROWS_WITH(MpidRelayLaw(g, -1e-3), "epsilon");
    CHECK_THROWS_WITH(MpidRelayLaw(g, nan), "epsilon");
    CHECK_THROWS_WITH(make_law("pid", g), "unknown control law 'pid'");
  }
  return flextune_test::report();
}
