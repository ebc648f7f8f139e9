// tune() against a dense oracle sweep (201 points, then a golden-section refinement of
// the best bracket) on two tasks inside the domain, every strategy bounded. The default
// surrogate is built once (cached under this test's build folder). Tolerances, from the
// regret measured here (and over 24 random tasks by benchmarks/tune_regret):
//   oracle, surrogate-then-oracle  measured 0.0034 % and 0.0014 % at worst here (over 24 random
//                                  tasks the oracle's worst: 0.005 % and 0.05 %, two seeds)
//                                  -> 0.02 %: a few times the worst seen; a lost polish
//                                  (DIRECT alone, 12 runs) measured 0.16 % mean, 2.3 % worst
//   surrogate                      measured 0.00 % and 0.15 % -> 0.5 % (3x the larger)
//   sweep (40 points, linear)      measured 0.06 % and 0.01 % -> 0.2 % (3x the larger;
//                                  set by the grid spacing of 25 641 V s/m^2)
#include <flextune/tune/default_surrogate.hpp>
#include <flextune/tune/tune.hpp>

#include "check.hpp"
#include "dense_optimum.hpp"

#include <cmath>
#include <cstdio>

using namespace flextune;
constexpr double kDeg = 3.14159265358979323846 / 180.0;

int main() {
  tune::DefaultSurrogateOptions so;
  const tune::DefaultSurrogate built = tune::default_surrogate(so);
  struct TaskCase {
    double theta_deg, mt, kp, kd;
  } cases[] = {{24, 0.5, 600, 400}, {15, 0.35, 500, 250}};
  for (const auto& tc : cases) {
    tune::TuneRequest request;
    request.task.theta_ref_rad = tc.theta_deg * kDeg;
    request.task.payload_mass_kg = tc.mt;
    request.task.gains = {tc.kp, tc.kd, 0};
    request.model = &built.model;
    const tune::OracleObjective oracle(request.arm, request.task, {"kvc"});
    double kvc_star = 0;
    const double c_star = flextune_test::dense_kvc_optimum(oracle, &kvc_star);
    for (const char* strategy : {"surrogate-then-oracle", "surrogate", "oracle", "sweep"}) {
      request.strategy = flextune::tune::parse_strategy(strategy);
      const tune::TuneSummary r = tune::tune(request);
      const double regret = r.objective_oracle / c_star - 1;
      std::printf(
          "task %4.1f deg %.2f kg Kp %3.0f Kd %3.0f | %-22s Kvc %9.0f C %.5e regret %+8.4f %% "
          "| %ld oracle, %ld surrogate evals, %.3f s (optimum Kvc %.0f C %.5e)\n",
          tc.theta_deg, tc.mt, tc.kp, tc.kd, strategy, r.kvc, r.objective_oracle, 100 * regret,
          r.oracle_evaluations, r.surrogate_evaluations, r.wall_time_s, kvc_star, c_star);
      CHECK(r.feasible && r.stable && r.settled);
      CHECK(regret > -1e-6);  // nothing beats the refined dense sweep
      const std::string s = strategy;
      const double limit = s == "surrogate" ? 5e-3 : s == "sweep" ? 2e-3 : 2e-4;
      CHECK(regret <= limit);
    }
  }
  // A task outside the surrogate's domain is refused, naming the variable.
  tune::TuneRequest outside;
  outside.task.theta_ref_rad = 60 * kDeg;
  outside.model = &built.model;
  CHECK_THROWS_WITH(tune::tune(outside), "outside the surrogate's domain");
  CHECK_THROWS_WITH(tune::tune(outside), "theta_ref_deg");
  outside.strategy =
      flextune::tune::parse_strategy("oracle");  // the oracle has no domain: it simply runs
  CHECK(tune::tune(outside).oracle_evaluations > 0);
  return flextune_test::report();
}
