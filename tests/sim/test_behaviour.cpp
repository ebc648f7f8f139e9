// Closed-loop behaviour on the default task (24°, 0.5 kg, Kp 600, Kd 400), DESIGN §2–§4:
//  - θref → −θref gives the same criterion under mpid (the law is odd in the state);
//  - PD comes to rest: θ(10 s) within 0.05° of θref;
//  - some Kvc in [0, 1e6] lowers the criterion at least 10× below Kvc = 0;
//  - Kvc = 3e6 completes inside the divergence bounds, with a criterion 1000× worse;
//  - the joint overshoots to about 24.7° at Kvc = 8e5 (DESIGN §4).
#include <flextune/control/law.hpp>
#include <flextune/plant/arm.hpp>
#include <flextune/sim/simulator.hpp>

#include "check.hpp"

#include <cmath>
#include <cstdio>

using namespace flextune;
constexpr double kDeg = 3.14159265358979323846 / 180.0;

int main() {
  const plant::ArmModel m = plant::build_arm(plant::ArmParams{});
  sim::SimulationOptions o;
  o.time_domain_metrics = true;

  auto run = [&](const control::ControlLaw& law, double theta_ref_deg) {
    sim::SimulationOptions oo = o;
    oo.theta_ref_rad = theta_ref_deg * kDeg;
    return sim::simulate(m, law, oo);
  };

  for (double kvc : {0.0, 2e5, 8e5}) {
    const control::MpidLaw law({600, 400, kvc});
    const double up = run(law, 24).criteria.criterion, down = run(law, -24).criteria.criterion;
    CHECK_NEAR(down, up, 1e-9, 0);
  }

  const sim::SimulationResult pd = run(control::PdLaw(600, 400), 24);
  CHECK(pd.stable);
  std::printf("PD: final error %.2e deg\n", pd.criteria.final_error_rad / kDeg);
  CHECK(std::fabs(pd.criteria.final_error_rad) < 0.05 * kDeg);

  const double c0 = run(control::MpidLaw({600, 400, 0}), 24).criteria.criterion;
  double best = c0, best_kvc = 0;
  for (int i = 0; i <= 20; ++i) {
    const double kvc = 5e4 * i;
    const double c = run(control::MpidLaw({600, 400, kvc}), 24).criteria.criterion;
    if (c < best) {
      best = c;
      best_kvc = kvc;
    }
  }
  std::printf("C(0) = %.5e, best on the 21-point grid C(%.0f) = %.5e (%.1fx lower)\n", c0, best_kvc,
              best, c0 / best);
  CHECK(best * 10 <= c0);

  const sim::SimulationResult large = run(control::MpidLaw({600, 400, 3e6}), 24);
  std::printf("Kvc = 3e6: stable %d, criterion %.4g, reason '%s'\n", large.stable,
              large.criteria.criterion, large.reason.c_str());
  // It stays inside the divergence bounds (so "stable" in DESIGN §3's sense: the run
  // completes) but vibrates: the criterion is three orders of magnitude above Kvc = 0
  // (measured 11.69 against 6.243e-3).
  CHECK(large.stable);
  CHECK(large.reason == "completed");
  CHECK(large.criteria.criterion > 1000 * c0);

  const sim::SimulationResult overshoot = run(control::MpidLaw({600, 400, 8e5}), 24);
  std::printf("Kvc = 8e5: peak joint angle %.3f deg\n", overshoot.criteria.peak_theta_rad / kDeg);
  CHECK_NEAR(overshoot.criteria.peak_theta_rad / kDeg, 24.7, 0, 0.1);
  return flextune_test::report();
}
