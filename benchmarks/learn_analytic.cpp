// The learning loop's optimiser core on published test functions standing in for the
// oracle (issue 11): truth evaluations until the best is within 1 % of the known minimum,
// over seeds, to compare with the kriging-EGO figures quoted there (21–25 on Branin,
// 131–170 on Hartmann-6).
//   ./build/benchmarks/learn_analytic [--seeds 30] [--first-seed 1] [--function branin|hartmann6]
//       [--budget 0] [--batch 1] [--model committee|kriging] [--nugget 1e-8]
//       [--tolerance 1e-3]
// Branin on [−5, 10] × [0, 15], f* = 0.397887; Hartmann-6 on [0, 1]⁶, f* = −3.32237
// (Dixon & Szegő 1978; the constants as in Jones, Schonlau & Welch 1998). The loop
// minimises log J, so it sees J = f for Branin (> 0) and J = f + 4 for Hartmann-6; the
// regret is |f − f*| / |f*|. A run that never gets within 1 % counts the budget.
#include <flextune/tune/learn.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

using namespace flextune;

namespace {

double branin(const double* x) {
  const double a = 1, b = 5.1 / (4 * M_PI * M_PI), c = 5 / M_PI, r = 6, s = 10, t = 1 / (8 * M_PI);
  const double u = x[1] - b * x[0] * x[0] + c * x[0] - r;
  return a * u * u + s * (1 - t) * std::cos(x[0]) + s;
}

double hartmann6(const double* x) {
  static const double alpha[4] = {1.0, 1.2, 3.0, 3.2};
  static const double A[4][6] = {{10, 3, 17, 3.5, 1.7, 8},
                                 {0.05, 10, 17, 0.1, 8, 14},
                                 {3, 3.5, 1.7, 10, 17, 8},
                                 {17, 8, 0.05, 10, 0.1, 14}};
  static const double P[4][6] = {{0.1312, 0.1696, 0.5569, 0.0124, 0.8283, 0.5886},
                                 {0.2329, 0.4135, 0.8307, 0.3736, 0.1004, 0.9991},
                                 {0.2348, 0.1451, 0.3522, 0.2883, 0.3047, 0.6650},
                                 {0.4047, 0.8828, 0.8732, 0.5743, 0.1091, 0.0381}};
  double f = 0;
  for (int i = 0; i < 4; ++i) {
    double e = 0;
    for (int j = 0; j < 6; ++j) e += A[i][j] * (x[j] - P[i][j]) * (x[j] - P[i][j]);
    f -= alpha[i] * std::exp(-e);
  }
  return f;
}

class Analytic final : public tune::Objective {
 public:
  Analytic(bool hartmann, double f_star)
      : Objective(std::vector<std::string>(hartmann ? 6 : 2, "x")),
        hartmann_(hartmann),
        f_star_(f_star) {}
  tune::Evaluation evaluate(const double* x) const override {
    count();
    const double f = hartmann_ ? hartmann6(x) : branin(x);
    const double best = best_regret_.empty() ? INFINITY : best_regret_.back();
    best_regret_.push_back(std::min(best, std::fabs(f - f_star_) / std::fabs(f_star_)));
    tune::Evaluation e;
    e.feasible = true;
    e.objective = hartmann_ ? f + 4 : f;
    return e;
  }
  double evaluations_to(double regret) const {
    for (std::size_t k = 0; k < best_regret_.size(); ++k) {
      if (best_regret_[k] <= regret) return static_cast<double>(k + 1);
    }
    return INFINITY;
  }
  double final_regret() const { return best_regret_.back(); }

 private:
  bool hartmann_;
  double f_star_;
  mutable std::vector<double> best_regret_;
};

}  // namespace

int main(int argc, char** argv) {
  int seeds = 30, budget = 0, batch = 1;
  unsigned long first_seed = 1;
  std::string function = "branin", model = "committee";
  tune::LearnOptions o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool v = i + 1 < argc;
    if (a == "--seeds" && v) {
      seeds = std::max(1, std::atoi(argv[++i]));
    } else if (a == "--first-seed" && v) {
      first_seed = std::strtoul(argv[++i], nullptr, 10);
    } else if (a == "--function" && v) {
      function = argv[++i];
    } else if (a == "--budget" && v) {
      budget = std::atoi(argv[++i]);
    } else if (a == "--nugget" && v) {
      o.kriging.nugget = std::atof(argv[++i]);
    } else if (a == "--tolerance" && v) {
      o.improvement_tolerance = std::atof(argv[++i]);
    } else if (a == "--model" && v) {
      model = argv[++i];
    } else if (a == "--batch" && v) {
      batch = std::atoi(argv[++i]);
    } else {
      std::fprintf(stderr, "unknown argument %s (see the comment at the top)\n", a.c_str());
      return 2;
    }
  }
  const bool hartmann = function == "hartmann6";
  if (!hartmann && function != "branin") {
    std::fprintf(stderr, "--function: branin or hartmann6, not %s\n", function.c_str());
    return 2;
  }
  if (hartmann) {
    o.lower.assign(6, 0.0);
    o.upper.assign(6, 1.0);
  } else {
    o.lower = {-5, 0};
    o.upper = {10, 15};
  }
  o.budget = budget > 0 ? budget : hartmann ? 250 : 60;
  o.batch = batch;
  try {
    o.model = tune::learn_model_from_name(model);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "--model: %s\n", e.what());
    return 2;
  }
  try {
    o.validate(hartmann ? 6 : 2);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  }
  const double f_star = hartmann ? -3.32237 : 0.397887;
  std::vector<double> to_one;
  int reached = 0, converged = 0;
  for (int k = 0; k < seeds; ++k) {
    o.seed = first_seed + static_cast<unsigned long>(k);
    o.committee.seed = o.seed;
    const Analytic f(hartmann, f_star);
    const tune::LearnResult r = tune::learn_minimize(f, o);
    const double n = f.evaluations_to(0.01);
    reached += std::isfinite(n) ? 1 : 0;
    converged += r.stop == tune::LearnStop::converged ? 1 : 0;
    to_one.push_back(std::isfinite(n) ? n : o.budget);
    std::printf("seed %2llu  evaluations to 1 %%: %5.0f  spent %4ld  final regret %.4f %%  %s\n",
                o.seed, n, f.evaluations(), 100 * f.final_regret(),
                std::string(tune::learn_stop_name(r.stop)).c_str());
  }
  std::sort(to_one.begin(), to_one.end());
  double mean = 0;
  for (double x : to_one) mean += x / static_cast<double>(to_one.size());
  std::printf(
      "\n%s, %s, %d seeds from %lu, budget %d, batch %d: within 1 %% on %d; evaluations to 1 %% "
      "mean %.1f, median %.0f, worst %.0f (a seed that never reached it counts the budget); "
      "stopped converged on %d\n",
      function.c_str(), model.c_str(), seeds, first_seed, o.budget, batch, reached, mean,
      to_one[to_one.size() / 2], to_one.back(), converged);
}
