// Accuracy of the criterion ∫δ²eᵗdt (DESIGN §3–§4):
//  - the independent implementation's check values (DESIGN §4);
//  - default tolerances against 100× tighter: within 1e-6 relative, on several tasks;
//  - the quadrature state against a trapezoid rule (Richardson-extrapolated) over a
//    dense trajectory;
//  - the three integrators agree at tight tolerances.
#include <flextune/control/law.hpp>
#include <flextune/plant/arm.hpp>
#include <flextune/sim/simulator.hpp>

#include "check.hpp"

#include <cmath>
#include <cstdio>

using namespace flextune;
constexpr double kDeg = 3.14159265358979323846 / 180.0;

struct Task {
  double theta_ref_deg, payload_kg, kp, kd, kvc;
};

double criterion(const Task& t, const sim::IntegratorSettings& s) {
  plant::ArmParams p;
  p.payload_mass_kg = t.payload_kg;
  const plant::ArmModel m = plant::build_arm(p);
  sim::SimulationOptions o;
  o.theta_ref_rad = t.theta_ref_deg * kDeg;
  o.secondary_criteria = false;
  o.integrator = s;
  const sim::SimulationResult r = sim::simulate(m, control::MpidLaw({t.kp, t.kd, t.kvc}), o);
  CHECK(r.stable);
  return r.criteria.criterion;
}

int main() {
  const sim::IntegratorSettings defaults;
  // DESIGN §4 check values (given to 6 digits).
  CHECK_NEAR(criterion({24, 0.5, 600, 400, 0}, defaults), 6.24308e-3, 1e-5, 0);
  CHECK_NEAR(criterion({24, 0.5, 600, 400, 8e5}, defaults), 7.23167e-4, 1e-5, 0);

  const Task tasks[] = {{24, 0.5, 600, 400, 0},      {24, 0.5, 600, 400, 2e5},
                        {24, 0.5, 600, 400, 8e5},    {5, 0.5, 300, 100, 5e5},
                        {18.2, 0.32, 523, 167, 7e4}, {14.4, 0.27, 752, 136, 5.2e5},
                        {25, 0.25, 800, 400, 1e6}};
  for (const Task& t : tasks) {
    const double c = criterion(t, defaults);
    const double tight = criterion(t, defaults.tightened(100));
    std::printf(
        "task %5.1f deg %4.2f kg Kp %3.0f Kd %3.0f Kvc %7.0f: C = %.9e, "
        "relative difference to 100x tighter %.2e\n",
        t.theta_ref_deg, t.payload_kg, t.kp, t.kd, t.kvc, c, std::fabs(c / tight - 1));
    CHECK_NEAR(c, tight, 1e-6, 0);
  }

  // Quadrature vs trapezoid over a dense trajectory (h and 2h, Richardson: O(h⁴)).
  {
    const plant::ArmModel m = plant::build_arm(plant::ArmParams{});
    sim::SimulationOptions o;
    o.sample_interval_s = 5e-5;
    o.integrator = defaults.tightened(100);
    const sim::SimulationResult r = sim::simulate(m, control::MpidLaw({600, 400, 2e5}), o);
    const auto& tr = r.trajectory;
    auto trapezoid = [&](std::size_t stride) {
      double sum = 0;
      for (std::size_t i = stride; i < tr.size(); i += stride) {
        const double f0 =
            tr.delta_m[i - stride] * tr.delta_m[i - stride] * std::exp(tr.t_s[i - stride]);
        const double f1 = tr.delta_m[i] * tr.delta_m[i] * std::exp(tr.t_s[i]);
        sum += 0.5 * (f0 + f1) * (tr.t_s[i] - tr.t_s[i - stride]);
      }
      return sum;
    };
    CHECK((tr.size() - 1) % 2 == 0);
    const double fine = trapezoid(1), coarse = trapezoid(2);
    const double extrapolated = fine + (fine - coarse) / 3;
    std::printf("quadrature state %.10e, trapezoid %.10e, Richardson %.10e\n", r.criteria.criterion,
                fine, extrapolated);
    CHECK_NEAR(r.criteria.criterion, extrapolated, 1e-6, 0);
    CHECK_NEAR(r.criteria.criterion, fine, 1e-4, 0);
  }

  // Independent integrators agree.
  const Task t{24, 0.5, 600, 400, 2e5};
  // Each at its own defaults, 100× tighter (dop853's default is 1e-5, the SUNDIALS ones 1e-8).
  const sim::IntegratorSettings adams =
      sim::IntegratorSettings::defaults_for(ode::Method::cvode_adams).tightened(100);
  const sim::IntegratorSettings bdf =
      sim::IntegratorSettings::defaults_for(ode::Method::cvode_bdf).tightened(100);
  const double c_erk = criterion(t, defaults.tightened(100));
  CHECK_NEAR(criterion(t, adams), c_erk, 1e-6, 0);
  CHECK_NEAR(criterion(t, bdf), c_erk, 1e-6, 0);
  return flextune_test::report();
}
