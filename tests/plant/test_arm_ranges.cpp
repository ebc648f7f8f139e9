// Plant parameters beyond physical ranges are refused naming the symbol, the value and
// the bound (1e308 used to fail later as "clamped-hub eigenproblem failed").
#include <flextune/plant/arm.hpp>

#include "check.hpp"

using namespace flextune::plant;

int main() {
  ArmParams p;
  p.payload_mass_kg = 1e308;
  CHECK_THROWS_WITH(build_arm(p), "Mt (payload mass, kg) = 1e+308: must be at most 10000");
  p = {};
  p.flexural_rigidity_N_m2 = 1e308;
  CHECK_THROWS_WITH(build_arm(p),
                    "EI (flexural rigidity, N m^2) = 1e+308: must be at most 1000000000");
  p = {};
  p.link_length_m = 1e-9;
  CHECK_THROWS_WITH(build_arm(p), "L (link length, m) = 1e-09: must be at least 0.001");
  p = {};
  p.mass_per_length_kg_m = 1e-300;
  CHECK_THROWS_WITH(build_arm(p), "rho (mass per length, kg/m) = 1e-300: must be at least 1e-06");
  p = {};
  p.payload_inertia_kg_m2 = 2e6;
  CHECK_THROWS_WITH(build_arm(p),
                    "Jt (payload inertia, kg m^2) = 2000000: must be at most 1000000");
  // The bounds themselves are accepted, and assemble a finite model.
  p = {};
  p.payload_mass_kg = 1e4;
  p.flexural_rigidity_N_m2 = 1e9;
  p.link_length_m = 100.0;
  CHECK(p.validation_error().empty());
  const ArmModel m = build_arm(p);
  CHECK(m.mass.allFinite() && m.stiffness.allFinite() && m.damping.allFinite());
  CHECK(m.clamped_hub_frequencies_rad_s.allFinite());
  return flextune_test::report();
}
