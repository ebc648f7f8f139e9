// Regret of the surrogate strategies over random tasks of the domain (the tests check two
// tasks; this is the wider picture):
//   ./build/benchmarks/tune_regret [tasks=24] [model.json ...]
// For each task (θref, Mt, Kp, Kd drawn uniformly from the default domain, seed fixed),
// the optimum is the best of a 201-point oracle sweep over Kvc ∈ [0, 1e6]; `surrogate`
// and `surrogate-then-oracle` are run with each model (default: the default surrogate,
// built or loaded from its cache) and their oracle criterion compared with it.
#include <flextune/tune/default_surrogate.hpp>
#include <flextune/tune/tune.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <random>
#include <string>
#include <vector>

using namespace flextune;

int main(int argc, char** argv) {
  const int tasks = argc > 1 ? std::max(1, std::atoi(argv[1])) : 24;
  std::vector<std::string> names;
  std::vector<surrogate::Model> models;
  for (int i = 2; i < argc; ++i) {
    names.emplace_back(argv[i]);
    models.push_back(surrogate::Model::load(argv[i]));
  }
  if (models.empty()) {
    const tune::DefaultSurrogate built = tune::default_surrogate({});
    names.push_back("default surrogate " + built.model_path.string());
    models.push_back(built.model);
  }
  const char* strategies[] = {"surrogate", "surrogate-then-oracle"};
  std::vector<std::vector<double>> regret(models.size() * 2);
  std::vector<std::vector<int>> oracle_evals(models.size() * 2);

  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> unit(0, 1);
  const auto deg = [](double rad) { return rad * 180.0 / M_PI; };
  for (int k = 0; k < tasks; ++k) {
    tune::TuneRequest base;
    base.task.theta_ref_rad = (5 + 20 * unit(rng)) * M_PI / 180;
    base.task.payload_mass_kg = 0.25 + 0.25 * unit(rng);
    base.task.gains.kp_V_per_rad = 300 + 500 * unit(rng);
    base.task.gains.kd_V_s_per_rad = 100 + 300 * unit(rng);
    tune::TuneRequest dense = base;
    dense.strategy = "sweep";
    dense.sweep_points = 201;
    const tune::TuneResult best = tune::tune(dense);
    std::printf("task %2d  %4.1f deg %.2f kg Kp %3.0f Kd %3.0f  optimum Kvc %7.0f C %.4e", k,
                deg(base.task.theta_ref_rad), base.task.payload_mass_kg,
                base.task.gains.kp_V_per_rad, base.task.gains.kd_V_s_per_rad, best.gains[0],
                best.criterion_oracle);
    for (std::size_t m = 0; m < models.size(); ++m) {
      for (int s = 0; s < 2; ++s) {
        tune::TuneRequest r = base;
        r.model = &models[m];
        r.strategy = strategies[s];
        const tune::TuneResult got = tune::tune(r);
        // An unstable answer is an infinite regret; the sweep's grid can be beaten a little.
        const double g = got.stable ? got.criterion_oracle / best.criterion_oracle - 1
                                    : std::numeric_limits<double>::infinity();
        regret[2 * m + s].push_back(g);
        oracle_evals[2 * m + s].push_back(got.oracle_evaluations);
        std::printf("  %s %+6.2f %%", s == 0 ? "sur" : "s-t-o", 100 * g);
      }
    }
    std::printf("\n");
  }
  std::printf("\nregret against the best of a 201-point oracle sweep, %d random tasks:\n", tasks);
  for (std::size_t m = 0; m < models.size(); ++m) {
    std::printf("%s\n", names[m].c_str());
    for (int s = 0; s < 2; ++s) {
      std::vector<double> v = regret[2 * m + s];
      std::sort(v.begin(), v.end());
      double mean = 0;
      for (double x : v) mean += x / static_cast<double>(v.size());
      const auto within = [&](double limit) {
        return std::count_if(v.begin(), v.end(), [&](double x) { return x <= limit; });
      };
      double evals = 0;
      for (int e : oracle_evals[2 * m + s]) evals += e / static_cast<double>(v.size());
      std::printf(
          "  %-22s mean %6.2f %%  median %6.2f %%  worst %6.2f %%  within 1 %%: %ld/%zu  "
          "within 3 %%: %ld/%zu  oracle evaluations %.1f\n",
          strategies[s], 100 * mean, 100 * v[v.size() / 2], 100 * v.back(), within(0.01), v.size(),
          within(0.03), v.size(), evals);
    }
  }
}
