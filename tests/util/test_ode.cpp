// ode::Integrator against exact solutions, for each method:
//  - y' = λy (λ = −1.3): y(t) = e^{λt};
//  - the harmonic oscillator y'' = −ω²y, y(0) = 1, y'(0) = 0: y = cos ωt, y' = −ω sin ωt;
//  - its root y = 0, found at t = π/(2ω) (a root function);
//  - ARKODE's Cash–Karp pair with a fixed step has order 5: halving h divides the error by
//    2⁵ = 32 (within 20 %); with error control, a 100× tighter rtol gives a smaller error,
//    and the error stays within a small multiple of the tolerance;
//  - an exception thrown by the system reaches the caller; misuse throws.
#include <flextune/util/ode.hpp>

#include "check.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

using namespace flextune;

namespace {

constexpr double kPi = 3.14159265358979323846;

class Decay final : public ode::System {
 public:
  explicit Decay(double lambda) : lambda_(lambda) {}
  int size() const override { return 1; }
  int rhs(double, const double* y, double* y_dot) override {
    y_dot[0] = lambda_ * y[0];
    return 0;
  }

 private:
  double lambda_;
};

class Oscillator final : public ode::System {
 public:
  explicit Oscillator(double omega, bool with_root = false) : omega_(omega), root_(with_root) {}
  int size() const override { return 2; }
  int rhs(double, const double* y, double* y_dot) override {
    y_dot[0] = y[1];
    y_dot[1] = -omega_ * omega_ * y[0];
    return 0;
  }
  int root_count() const override { return root_ ? 1 : 0; }
  void roots(double, const double* y, double* g) override { g[0] = y[0]; }

 private:
  double omega_;
  bool root_;
};

class Throwing final : public ode::System {
 public:
  int size() const override { return 1; }
  int rhs(double t, const double*, double* y_dot) override {
    if (t > 0.5) throw std::runtime_error("rhs failed on purpose");
    y_dot[0] = 1;
    return 0;
  }
};

ode::Options options(ode::Method method, double rtol) {
  ode::Options o;
  o.method = method;
  o.relative_tolerance = rtol;
  o.absolute_tolerance = {rtol * 1e-2};
  return o;
}

// Error of the oscillator at t_final (max over position and velocity/ω).
double oscillator_error(const ode::Options& o, double omega, double t_final) {
  Oscillator sys(omega);
  ode::Integrator in(sys, 0.0, {1.0, 0.0}, o);
  const ode::StepResult r = in.advance(t_final);
  CHECK(r.outcome == ode::Outcome::reached);
  const double* y = in.state();
  return std::max(std::fabs(y[0] - std::cos(omega * t_final)),
                  std::fabs(y[1] / omega + std::sin(omega * t_final)));
}

}  // namespace

int main() {
  for (const ode::Method method :
       {ode::Method::arkode_erk, ode::Method::cvode_adams, ode::Method::cvode_bdf}) {
    const std::string name = ode::method_name(method);
    // y' = λy on [0, 4], compared at several output times.
    {
      Decay sys(-1.3);
      ode::Integrator in(sys, 0.0, {2.0}, options(method, 1e-9));
      double worst = 0;
      for (double t = 0.5; t <= 4.0; t += 0.5) {
        const ode::StepResult r = in.advance(t);
        CHECK(r.outcome == ode::Outcome::reached);
        CHECK_NEAR(r.t, t, 0, 1e-14);
        worst = std::max(worst, std::fabs(in.state()[0] - 2.0 * std::exp(-1.3 * t)) /
                                    (2.0 * std::exp(-1.3 * t)));
      }
      std::printf("%s: y' = -1.3 y, rtol 1e-9: max relative error %.2e\n", name.c_str(), worst);
      // Global error within 100× the local tolerance (measured ≤ 3e-8 over the methods:
      // the per-step control does not bound the accumulated error, but keeps it of that order).
      CHECK(worst <= 1e-7);
      CHECK(in.statistics().steps > 0 && in.statistics().rhs_evaluations > in.statistics().steps);
    }
    // Harmonic oscillator over five periods; a tighter tolerance gives a smaller error.
    {
      const double omega = 3.0, t_final = 5 * 2 * kPi / omega;
      const double coarse = oscillator_error(options(method, 1e-6), omega, t_final);
      const double fine = oscillator_error(options(method, 1e-8), omega, t_final);
      std::printf("%s: oscillator error %.2e at rtol 1e-6, %.2e at rtol 1e-8\n", name.c_str(),
                  coarse, fine);
      CHECK(coarse <= 1e-6 * 200);  // measured ≤ 4e-5
      CHECK(fine <= 1e-8 * 200);
      CHECK(fine * 10 <= coarse);  // the tolerance acts (ideally 100×)
    }
    // The first zero of cos ωt, found as a root.
    {
      const double omega = 2.0;
      Oscillator sys(omega, true);
      ode::Integrator in(sys, 0.0, {1.0, 0.0}, options(method, 1e-10));
      const ode::StepResult r = in.advance(3.0);
      CHECK(r.outcome == ode::Outcome::root);
      CHECK(r.roots_found.size() == 1 && r.roots_found[0] == -1);  // decreasing through 0
      CHECK_NEAR(r.t, kPi / (2 * omega), 0, 1e-8);
      CHECK_NEAR(in.state()[1], -omega, 1e-7, 0);
    }
    // An exception from the system crosses the C integrator and reaches the caller.
    {
      Throwing sys;
      ode::Integrator in(sys, 0.0, {0.0}, options(method, 1e-8));
      CHECK_THROWS_WITH(in.advance(1.0), "rhs failed on purpose");
    }
  }

  // Order of convergence: Cash–Karp's 5th-order solution with fixed steps h, h/2, h/4 on
  // the oscillator (ω = 1, t = 2π, steps dividing it exactly).
  {
    double previous = 0;
    for (const int steps : {40, 80, 160}) {
      ode::Options o = options(ode::Method::arkode_erk, 1e-6);
      o.fixed_step_s = 2 * kPi / steps;
      const double err = oscillator_error(o, 1.0, 2 * kPi);
      std::printf("Cash-Karp, fixed step 2pi/%d: error %.3e", steps, err);
      if (previous > 0) {
        std::printf(", ratio %.2f (2^5 = 32)", previous / err);
        CHECK_NEAR(previous / err, 32.0, 0.2, 0);
      }
      std::printf("\n");
      previous = err;
    }
    // The Bogacki–Shampine pair's 3rd-order solution: ratio 2³ = 8.
    previous = 0;
    for (const int steps : {100, 200, 400}) {
      ode::Options o = options(ode::Method::arkode_erk, 1e-6);
      o.erk_table = "ARKODE_BOGACKI_SHAMPINE_4_2_3";
      o.fixed_step_s = 2 * kPi / steps;
      const double err = oscillator_error(o, 1.0, 2 * kPi);
      if (previous > 0) {
        std::printf("Bogacki-Shampine, fixed step 2pi/%d: ratio %.2f (2^3 = 8)\n", steps,
                    previous / err);
        CHECK_NEAR(previous / err, 8.0, 0.2, 0);
      }
      previous = err;
    }
  }

  // Misuse.
  {
    Decay sys(-1);
    CHECK_THROWS_WITH(ode::Integrator(sys, 0.0, {1.0, 2.0}, ode::Options{}),
                      "initial state has 2 components");
    ode::Options o;
    o.erk_table = "ARKODE_NO_SUCH_TABLE";
    CHECK_THROWS_WITH(ode::Integrator(sys, 0.0, {1.0}, o), "unknown ARKODE ERK table");
    o = ode::Options{};
    o.fixed_step_s = -1;
    CHECK_THROWS_WITH(ode::Integrator(sys, 0.0, {1.0}, o), "fixed_step_s = -1");
    o.fixed_step_s = 0.1;
    o.method = ode::Method::cvode_bdf;
    CHECK_THROWS_WITH(ode::Integrator(sys, 0.0, {1.0}, o), "needs the arkode-erk method");
    CHECK_THROWS_WITH(ode::parse_method("euler"), "euler");
    CHECK(ode::parse_method("cvode-bdf") == ode::Method::cvode_bdf);
    CHECK(ode::method_name(ode::Method::cvode_adams) == "cvode-adams");
  }
  return flextune_test::report();
}
