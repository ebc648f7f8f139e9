// Bad plant parameters are rejected with the offending name and value.
#include <flextune/plant/arm.hpp>

#include "check.hpp"

#include <cmath>
#include <limits>

using namespace flextune::plant;

int main() {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  ArmParams p;
  CHECK(p.validation_error().empty());

  p = {};
  p.flexural_rigidity_N_m2 = nan;
  CHECK_THROWS_WITH(build_arm(p), "EI (flexural rigidity, N m^2) = nan: must be finite");
  p = {};
  p.payload_mass_kg = -0.1;
  CHECK_THROWS_WITH(build_arm(p), "Mt (payload mass, kg) = -0.1: must be non-negative");
  p = {};
  p.link_length_m = 0;
  CHECK_THROWS_WITH(build_arm(p), "L (link length, m) = 0: must be positive");
  p = {};
  p.modal_damping_ratio = 1.5;
  CHECK_THROWS_WITH(build_arm(p), "zeta");
  p = {};
  p.modes = 0;
  CHECK_THROWS_WITH(build_arm(p), "N (retained modes) = 0");
  p.modes = 9;
  CHECK_THROWS_WITH(build_arm(p), "N (retained modes) = 9");
  p = {};
  p.hub_inertia_kg_m2 = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH(exact_clamped_tip_mass_frequencies(p, 2), "Jh");
  return flextune_test::report();
}
