// The oracle's fast path (sim/fast_oracle.hpp, util/dop853.hpp):
//  - the Dormand–Prince 8(5,3) table is 8th order and its interpolant 7th (fixed steps on
//    a smooth problem, error ratio on halving h);
//  - ≥ 100 random tasks of the default domain (seed 2, never used to choose the defaults;
//    those were chosen on seed 1 with benchmarks/oracle_accuracy): the default settings'
//    criterion within 1e-6 relative of CVODE at rtol 1e-13 with the kink located
//    (tests/sim/oracle_reference.hpp), stability verdicts equal; the same for N = 1, 3, 5
//    on fewer tasks;
//  - the secondary criteria, saturation and the divergence verdict agree with SUNDIALS at
//    tight tolerances;
//  - a law the fast path does not take runs on SUNDIALS; ode::Integrator refuses dop853.
#include <flextune/control/law.hpp>
#include <flextune/plant/arm.hpp>
#include <flextune/sim/simulator.hpp>
#include <flextune/util/dop853.hpp>

#include "check.hpp"
#include "sim/oracle_reference.hpp"

#include <cmath>
#include <cstdio>

using namespace flextune;
constexpr double kDeg = 3.14159265358979323846 / 180.0;

namespace {

// y'' = −y − 0.1 y' + cos(t) (smooth, oscillatory), exact solution by a far finer run.
struct Forced {
  void operator()(double t, const ode::dop853::Vec<2>& y, ode::dop853::Vec<2>& dy) const {
    dy[0] = y[1];
    dy[1] = -y[0] - 0.1 * y[1] + std::cos(t);
  }
};

// Integrates [0, 4] with n fixed steps; returns the end state and, in mid, the
// interpolant at t = 4 − h/2 (mid-step of the last step).
ode::dop853::Vec<2> fixed_steps(int n, double& mid) {
  namespace rk = ode::dop853;
  Forced f;
  rk::Vec<2> y{1.0, 0.0}, y_new, e5, e3;
  rk::Stages<2> st;
  rk::Dense<2> d;
  const double h = 4.0 / n;
  double t = 0;
  f(t, y, st.k[0]);
  for (int i = 0; i < n; ++i) {
    rk::step(f, t, h, y, st, y_new, e5, e3);
    f(t + h, y_new, st.k[12]);
    if (i == n - 1) {
      rk::dense(f, t, h, y, y_new, st, d);
      rk::Vec<2> m;
      d.at(t + 0.5 * h, m);
      mid = m[0];
    }
    t += h;
    y = y_new;
    st.k[0] = st.k[12];
  }
  return y;
}

void check_order() {
  double mid_ref = 0;
  // The reference: 4096 steps (error ~1e-16); the midpoint of its last step is not the
  // midpoint of a coarse step, so the interpolant is checked against the exact value at
  // t = 4 − h/2 from a fine run ending there instead.
  const auto ref = fixed_steps(4096, mid_ref);
  double prev = 0, prev_mid = 0;
  for (int n : {8, 16}) {  // 32 steps reach rounding (1e-14)
    double mid = 0;
    const auto y = fixed_steps(n, mid);
    const double err = std::fabs(y[0] - ref[0]);
    // Exact value at 4 − h/2: a fine fixed-step run over [0, 4 − h/2] in 2048·n steps.
    double exact_mid = 0;
    {
      namespace rk = ode::dop853;
      Forced f;
      rk::Vec<2> z{1.0, 0.0}, z_new, e5, e3;
      rk::Stages<2> st;
      const int m = 256 * n;
      const double h = (4.0 - 0.5 * 4.0 / n) / m;
      double t = 0;
      f(t, z, st.k[0]);
      for (int i = 0; i < m; ++i) {
        rk::step(f, t, h, z, st, z_new, e5, e3);
        t += h;
        z = z_new;
        f(t, z, st.k[0]);
      }
      exact_mid = z[0];
    }
    const double err_mid = std::fabs(mid - exact_mid);
    if (prev > 0) {
      const double order = std::log2(prev / err);
      const double order_mid = std::log2(prev_mid / err_mid);
      std::printf(
          "fixed steps %d: end error %.3e (order %.2f), interpolant error %.3e (order %.2f)\n", n,
          err, order, err_mid, order_mid);
      CHECK(order > 7.6 && order < 8.6);
      // The interpolant's local error is O(h^8) (7th order): with the end error O(h^8)
      // globally, the mid-step error also falls as about 2^8 per halving.
      CHECK(order_mid > 6.8 && order_mid < 8.8);
    } else {
      std::printf("fixed steps %d: end error %.3e, interpolant error %.3e\n", n, err, err_mid);
    }
    prev = err;
    prev_mid = err_mid;
  }
}

sim::SimulationResult run_default(const plant::ArmModel& m, const control::ControlLaw& law,
                                  double theta_ref_rad, bool secondary = false) {
  sim::SimulationOptions o;
  o.theta_ref_rad = theta_ref_rad;
  o.secondary_criteria = secondary;
  return sim::simulate(m, law, o);
}

// Worst relative criterion error of the default settings on `count` random tasks of seed
// `seed` with N modes; every compared task must be within 1e-6. Returns how many compared.
int check_random_tasks(unsigned seed, int count, int modes) {
  double worst = 0;
  int compared = 0;
  for (const auto& task : flextune_test::random_tasks(seed, count)) {
    plant::ArmParams p;
    p.modes = modes;
    p.payload_mass_kg = task.payload_kg;
    const plant::ArmModel model = plant::build_arm(p);
    const control::Gains g{task.kp, task.kd, task.kvc};
    const double theta_ref = task.theta_ref_deg * kDeg;
    const auto ref = flextune_test::reference_criterion(model, g, theta_ref);
    const sim::SimulationResult r = run_default(model, control::MpidLaw(g), theta_ref);
    CHECK(r.stable == ref.stable);
    if (!r.stable || !ref.stable) continue;
    ++compared;
    const double err = std::fabs(r.criteria.criterion / ref.criterion - 1);
    worst = std::max(worst, err);
    if (err > 1e-6) {
      std::fprintf(stderr, "task %.4f deg %.4f kg Kp %.2f Kd %.2f Kvc %.6g: error %.3e\n",
                   task.theta_ref_deg, task.payload_kg, task.kp, task.kd, task.kvc, err);
    }
    CHECK_NEAR(r.criteria.criterion, ref.criterion, 1e-6, 0);
  }
  std::printf("seed %u, N = %d: %d of %d tasks stable and compared, worst relative error %.3e\n",
              seed, modes, compared, count, worst);
  return compared;
}

// dop853 against CVODE Adams at rtol 1e-12 (SUNDIALS path of the simulator) with the
// secondary criteria and a saturating actuator: every integral within 1e-6 relative.
void check_against_sundials(double u_max_V, double kvc) {
  const plant::ArmModel m = plant::build_arm(plant::ArmParams{});
  const control::MpidLaw law({600, 400, kvc});
  sim::SimulationOptions o;
  o.theta_ref_rad = 24 * kDeg;
  o.max_abs_command_V = u_max_V;
  const sim::SimulationResult fast = sim::simulate(m, law, o);
  o.integrator = sim::IntegratorSettings::defaults_for(ode::Method::cvode_adams).tightened(1e4);
  const sim::SimulationResult tight = sim::simulate(m, law, o);
  std::printf("u_max %g Kvc %g: C %.10e vs %.10e, ITAE %.10e vs %.10e\n", u_max_V, kvc,
              fast.criteria.criterion, tight.criteria.criterion, fast.criteria.itae_error,
              tight.criteria.itae_error);
  CHECK(fast.stable && tight.stable);
  CHECK_NEAR(fast.criteria.criterion, tight.criteria.criterion, 1e-6, 0);
  CHECK_NEAR(fast.criteria.integral_delta_sq, tight.criteria.integral_delta_sq, 1e-6, 0);
  CHECK_NEAR(fast.criteria.integral_t_delta_sq, tight.criteria.integral_t_delta_sq, 1e-6, 0);
  CHECK_NEAR(fast.criteria.ise_error, tight.criteria.ise_error, 1e-6, 0);
  CHECK_NEAR(fast.criteria.itae_error, tight.criteria.itae_error, 1e-6, 0);
  // |e(t_final)| is ~6e-7 rad here: measured to 1.2e-10 rad absolute (the state's own
  // accuracy), checked to 1e-9 rad (2.5e-9 of the move).
  CHECK_NEAR(fast.criteria.final_error_rad, tight.criteria.final_error_rad, 0, 1e-9);
}

}  // namespace

int main() {
  check_order();

  CHECK(check_random_tasks(2, 110, 2) >= 100);
  check_random_tasks(3, 8, 1);
  check_random_tasks(3, 6, 3);
  check_random_tasks(3, 6, 5);

  // Saturation changes regime (|u| = u_max at the start: 600·0.42 V ≫ 10 V); the
  // secondary criteria hold σe for |e| in ∫t|e|.
  check_against_sundials(std::numeric_limits<double>::infinity(), 2e5);
  check_against_sundials(10.0, 2e5);
  check_against_sundials(10.0, 0.0);

  // A destabilising Kvc: the same verdict and reason as SUNDIALS, ended at the same time.
  {
    const plant::ArmModel m = plant::build_arm(plant::ArmParams{});
    const control::MpidLaw law({600, 400, 5e7});
    sim::SimulationOptions o;
    const sim::SimulationResult fast = sim::simulate(m, law, o);
    o.integrator = sim::IntegratorSettings::defaults_for(ode::Method::arkode_erk);
    const sim::SimulationResult slow = sim::simulate(m, law, o);
    std::printf("Kvc 5e7: %s | %s\n", fast.reason.c_str(), slow.reason.c_str());
    CHECK(!fast.stable && !slow.stable);
    CHECK(std::isinf(fast.criteria.criterion));
    CHECK(fast.reason.substr(0, 30) == slow.reason.substr(0, 30));
    CHECK_NEAR(fast.t_end_s, slow.t_end_s, 1e-3, 0);
  }

  // mpid-relay is not the fast path's: asked for dop853, it runs ARKODE at the equivalent
  // settings (identical numbers to asking for those).
  {
    const plant::ArmModel m = plant::build_arm(plant::ArmParams{});
    const auto relay = control::make_law("mpid-relay", {600, 400, 2e5});
    sim::SimulationOptions o;
    const sim::SimulationResult a = sim::simulate(m, *relay, o);
    o.integrator = o.integrator.sundials_equivalent();
    CHECK(o.integrator.method == ode::Method::arkode_erk);
    CHECK(o.integrator.relative_tolerance == 1e-8);
    const sim::SimulationResult b = sim::simulate(m, *relay, o);
    CHECK(a.criteria.criterion == b.criteria.criterion);
    CHECK(a.rhs_evaluations == b.rhs_evaluations);
  }

  {
    struct Zero final : ode::System {
      int size() const override { return 1; }
      int rhs(double, const double*, double* d) override {
        d[0] = 0;
        return 0;
      }
    } zero;
    ode::Options o;
    o.method = ode::Method::dop853;
    auto make = [&] { ode::Integrator integrator(zero, 0.0, {0.0}, o); };
    CHECK_THROWS_WITH(make(), "dop853 is the arm simulator's own path");
  }
  CHECK(ode::parse_method("dop853") == ode::Method::dop853);
  CHECK(ode::method_name(ode::Method::dop853) == "dop853");
  return flextune_test::report();
}
