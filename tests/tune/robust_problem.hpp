// The robust problem several tune tests share: Kvc at a task of the default domain
// (θref 18°, Mt 0.375 kg, Kp 450, Kd 250), Mt uncertain in [0.25, 0.5], no nominal
// comparison, no curve.
#pragma once

#include <flextune/tune/robust.hpp>

#include <cmath>

namespace flextune_test {

inline flextune::tune::RobustRequest robust_problem(flextune::tune::Strategy strategy) {
  flextune::tune::RobustRequest r;
  r.nominal.task.theta_ref_rad = 18 * M_PI / 180;
  r.nominal.task.payload_mass_kg = 0.375;
  r.nominal.arm.payload_mass_kg = 0.375;
  r.nominal.task.gains.kp_V_per_rad = 450;
  r.nominal.task.gains.kd_V_s_per_rad = 250;
  r.nominal.strategy = strategy;
  r.uncertainty.parameters = {{"payload_kg", 0.25, 0.5}};
  r.compare_nominal = false;
  r.curve_points = 0;
  return r;
}

}  // namespace flextune_test
