// Assumed-modes frequencies with the hub locked against the exact roots of the
// clamped beam with a tip mass (DESIGN §1): the first within 0.5 % at N = 2, and every
// retained frequency approaching the exact one from above, monotonically in N.
#include <flextune/plant/arm.hpp>

#include "check.hpp"

#include <cstdio>

using namespace flextune::plant;

void check_convergence(ArmParams p, const char* label) {
  const std::vector<double> exact = exact_clamped_tip_mass_frequencies(p, 5);
  CHECK(exact.size() == 5);
  std::vector<double> previous(5, 1e300);
  for (int n = 1; n <= 5; ++n) {
    p.modes = n;
    const ArmModel m = build_arm(p);
    for (int i = 0; i < n; ++i) {
      const double w = m.clamped_hub_frequencies_rad_s(i);
      CHECK(w >= exact[i] * (1 - 1e-12));     // from above (Rayleigh–Ritz)
      CHECK(w <= previous[i] * (1 + 1e-12));  // monotonically
      previous[i] = w;
    }
    std::printf("%s N=%d: w1 = %.5f (exact %.5f, +%.3f %%)\n", label, n,
                m.clamped_hub_frequencies_rad_s(0), exact[0],
                100 * (m.clamped_hub_frequencies_rad_s(0) / exact[0] - 1));
    if (n == 2) CHECK_NEAR(m.clamped_hub_frequencies_rad_s(0), exact[0], 0.005, 0);
  }
  CHECK_NEAR(previous[0], exact[0], 1e-3, 0);  // N = 5 converged well below 0.1 %
}

int main() {
  ArmParams p;  // Mt = 0.5 kg
  const std::vector<double> exact = exact_clamped_tip_mass_frequencies(p, 2);
  CHECK_NEAR(exact[0], 9.977, 1e-4, 0);  // DESIGN §1 check value
  p.modes = 2;
  CHECK_NEAR(build_arm(p).clamped_hub_frequencies_rad_s(0), 9.995, 1e-4, 0);
  check_convergence(p, "Mt 0.50");
  p.payload_mass_kg = 0.25;
  check_convergence(p, "Mt 0.25");

  // Without payload the roots are the bare-beam β_i: ω = (β/L)² √(EI/ρ).
  p.payload_mass_kg = 0.0;
  const std::vector<double> bare = exact_clamped_tip_mass_frequencies(p, 2);
  const double scale = std::sqrt(p.flexural_rigidity_N_m2 / p.mass_per_length_kg_m) /
                       (p.link_length_m * p.link_length_m);
  CHECK_NEAR(bare[0], 1.8751040687 * 1.8751040687 * scale, 1e-9, 0);
  CHECK_NEAR(bare[1], 4.6940911330 * 4.6940911330 * scale, 1e-9, 0);

  // With a payload inertia the exact equation has extra terms; the assumed modes
  // (which carry Jt in M) must still converge to it from above.
  p.payload_mass_kg = 0.5;
  p.payload_inertia_kg_m2 = 2e-3;
  check_convergence(p, "Mt 0.50, Jt 2e-3");
  return flextune_test::report();
}
