// tune() against a dense oracle sweep (201 points, then a golden-section refinement of
// the best bracket) on two tasks inside the domain: surrogate-then-oracle within 2 % of
// the optimum, surrogate within 10 % (issue thresholds; goals 1 % and 3 %). The default
// surrogate is built once (cached under this test's build folder).
#include <flextune/tune/default_surrogate.hpp>
#include <flextune/tune/tune.hpp>

#include "check.hpp"

#include <cmath>
#include <cstdio>

using namespace flextune;
constexpr double kDeg = 3.14159265358979323846 / 180.0;

double dense_optimum(const tune::OracleObjective& oracle, double* kvc_best) {
  const int n = 201;
  double best = INFINITY;
  int best_i = 0;
  std::vector<double> c(n);
  for (int i = 0; i < n; ++i) {
    const double k = 1e6 * i / (n - 1);
    const tune::Evaluation e = oracle.evaluate(&k);
    c[i] = e.feasible ? e.criterion : INFINITY;
    if (c[i] < best) {
      best = c[i];
      best_i = i;
    }
  }
  // Golden-section search inside the bracket around the best grid point.
  double a = 1e6 * std::max(0, best_i - 1) / (n - 1),
         b = 1e6 * std::min(n - 1, best_i + 1) / (n - 1);
  const double g = (std::sqrt(5.0) - 1) / 2;
  auto C = [&](double k) {
    const tune::Evaluation e = oracle.evaluate(&k);
    return e.feasible ? e.criterion : INFINITY;
  };
  double x1 = b - g * (b - a), x2 = a + g * (b - a), f1 = C(x1), f2 = C(x2);
  for (int it = 0; it < 30; ++it) {
    if (f1 < f2) {
      b = x2, x2 = x1, f2 = f1, x1 = b - g * (b - a), f1 = C(x1);
    } else {
      a = x1, x1 = x2, f1 = f2, x2 = a + g * (b - a), f2 = C(x2);
    }
  }
  *kvc_best = f1 < f2 ? x1 : x2;
  return std::min({best, f1, f2});
}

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
    const double c_star = dense_optimum(oracle, &kvc_star);
    for (const char* strategy : {"surrogate-then-oracle", "surrogate", "oracle", "sweep"}) {
      request.strategy = strategy;
      const tune::TuneResult r = tune::tune(request);
      const double regret = r.criterion_oracle / c_star - 1;
      std::printf(
          "task %4.1f deg %.2f kg Kp %3.0f Kd %3.0f | %-22s Kvc %9.0f C %.5e regret %+6.2f %% "
          "| %ld oracle, %ld surrogate evals, %.3f s (optimum Kvc %.0f C %.5e)\n",
          tc.theta_deg, tc.mt, tc.kp, tc.kd, strategy, r.kvc, r.criterion_oracle, 100 * regret,
          r.oracle_evaluations, r.surrogate_evaluations, r.wall_time_s, kvc_star, c_star);
      CHECK(r.found && r.stable);
      CHECK(regret > -1e-6);  // nothing beats the refined dense sweep
      if (std::string(strategy) == "surrogate-then-oracle") CHECK(regret <= 0.02);
      if (std::string(strategy) == "surrogate") CHECK(regret <= 0.10);
    }
  }
  // A task outside the surrogate's domain is refused, naming the variable.
  tune::TuneRequest outside;
  outside.task.theta_ref_rad = 60 * kDeg;
  outside.model = &built.model;
  CHECK_THROWS_WITH(tune::tune(outside), "outside the surrogate's domain");
  CHECK_THROWS_WITH(tune::tune(outside), "theta_ref_deg");
  outside.strategy = "oracle";  // the oracle has no domain: it simply runs
  CHECK(tune::tune(outside).oracle_evaluations > 0);
  return flextune_test::report();
}
