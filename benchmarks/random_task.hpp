// A task drawn uniformly from the default surrogate's domain (θref 5–25°, Mt 0.25–0.5 kg,
// Kp 300–800, Kd 100–400), as benchmarks/tune_regret and learn_loop draw them: the order of
// the draws fixes the tasks of a seed, so the figures of docs/ depend on it.
#pragma once

#include <flextune/tune/objective.hpp>

#include <cmath>
#include <random>

namespace flextune_bench {

/// The next task from rng; its θref in degrees in *theta_deg (for the report).
inline flextune::tune::Task random_task(std::mt19937_64& rng, double* theta_deg) {
  std::uniform_real_distribution<double> unit(0, 1);
  flextune::tune::Task task;
  *theta_deg = 5 + 20 * unit(rng);
  task.theta_ref_rad = *theta_deg * M_PI / 180;
  task.payload_mass_kg = 0.25 + 0.25 * unit(rng);
  task.gains.kp_V_per_rad = 300 + 500 * unit(rng);
  task.gains.kd_V_s_per_rad = 100 + 300 * unit(rng);
  return task;
}

}  // namespace flextune_bench
