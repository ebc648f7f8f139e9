// Regret of the tuning strategies over random tasks of the domain (the tests check two
// tasks; this is the wider picture):
//   ./build/benchmarks/tune_regret [--tasks 24] [--seed 11] [--no-surrogate]
//       [--oracle budget:polish:log_offset ...] [--model model.json ...]
// For each task (θref, Mt, Kp, Kd drawn uniformly from the default domain with the seed),
// the optimum is the best of a 201-point oracle sweep over Kvc ∈ [0, 1e6] refined by a
// golden-section search in the best bracket (settled runs only). Reported: the `oracle`
// strategy with its defaults and with each --oracle configuration, and `surrogate` and
// `surrogate-then-oracle` with each model (default: the default surrogate, built or
// loaded from its cache), each as regret C/C* − 1: mean, median, worst, within 1 %, and
// oracle evaluations.
#include <flextune/tune/default_surrogate.hpp>
#include <flextune/tune/tune.hpp>

#include "dense_optimum.hpp"
#include "random_task.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

using namespace flextune;

namespace {

struct Column {
  std::string name;
  tune::TuneRequest settings;  // strategy, budgets, model
  std::vector<double> regret;
  std::vector<long> oracle_evaluations;
  double wall_s = 0;
};

}  // namespace

int main(int argc, char** argv) {
  int tasks = 24;
  unsigned long seed = 11;
  bool surrogates = true;
  std::vector<std::string> oracle_configs, model_paths;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    if (a == "--tasks" && has_value) {
      tasks = std::max(1, std::atoi(argv[++i]));
    } else if (a == "--seed" && has_value) {
      seed = std::strtoul(argv[++i], nullptr, 10);
    } else if (a == "--no-surrogate") {
      surrogates = false;
    } else if (a == "--oracle" && has_value) {
      oracle_configs.emplace_back(argv[++i]);
    } else if (a == "--model" && has_value) {
      model_paths.emplace_back(argv[++i]);
    } else {
      std::fprintf(stderr, "unknown argument %s (see the comment at the top)\n", a.c_str());
      return 2;
    }
  }
  std::vector<surrogate::Model> models;
  std::vector<std::string> model_names;
  if (surrogates) {
    for (const auto& p : model_paths) {
      models.push_back(surrogate::Model::load(p));
      model_names.push_back(p);
    }
    if (models.empty()) {
      const tune::DefaultSurrogate built = tune::default_surrogate({});
      models.push_back(built.model);
      model_names.push_back("default surrogate");
    }
  }

  std::vector<Column> columns;
  {
    Column c;
    c.settings.strategy = flextune::tune::parse_strategy("oracle");
    const tune::TuneRequest d;
    c.name = "oracle (default " + std::to_string(d.oracle_budget) + ":" +
             std::to_string(d.oracle_polish_budget) + ":" + std::to_string(d.kvc_log_offset) + ")";
    columns.push_back(c);
  }
  for (const auto& config : oracle_configs) {
    Column c;
    c.settings.strategy = flextune::tune::parse_strategy("oracle");
    int budget = 0, polish = 0;
    double offset = 0;
    if (std::sscanf(config.c_str(), "%d:%d:%lf", &budget, &polish, &offset) != 3) {
      std::fprintf(stderr, "--oracle wants budget:polish:log_offset, got %s\n", config.c_str());
      return 2;
    }
    c.settings.oracle_budget = budget;
    c.settings.oracle_polish_budget = polish;
    c.settings.kvc_log_offset = offset;
    c.name = "oracle " + config;
    columns.push_back(c);
  }
  for (std::size_t m = 0; m < models.size(); ++m) {
    for (const char* s : {"surrogate", "surrogate-then-oracle"}) {
      Column c;
      c.settings.strategy = flextune::tune::parse_strategy(s);
      c.settings.model = &models[m];
      c.name = std::string(s) + " (" + model_names[m] + ")";
      columns.push_back(c);
    }
  }

  std::mt19937_64 rng(seed);
  double reference_wall_s = 0;
  long reference_evaluations = 0;
  for (int k = 0; k < tasks; ++k) {
    tune::TuneRequest base;
    double theta_deg = 0;
    base.task = flextune_bench::random_task(rng, &theta_deg);
    const tune::OracleObjective oracle(base.arm, base.task, {"kvc"});
    double kvc_star = 0;
    const auto t0 = std::chrono::steady_clock::now();
    const double c_star =
        flextune_test::dense_kvc_optimum(oracle, &kvc_star, &reference_evaluations);
    reference_wall_s +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("task %2d  %4.1f deg %.2f kg Kp %3.0f Kd %3.0f  optimum Kvc %7.0f C %.4e", k,
                theta_deg, base.task.payload_mass_kg, base.task.gains.kp_V_per_rad,
                base.task.gains.kd_V_s_per_rad, kvc_star, c_star);
    for (Column& c : columns) {
      tune::TuneRequest r = c.settings;
      r.task = base.task;
      const tune::TuneSummary got = tune::tune(r);
      // An unsettled answer is an infinite regret; nothing should beat the refined sweep.
      const double g = got.feasible ? got.objective_oracle / c_star - 1
                                    : std::numeric_limits<double>::infinity();
      c.regret.push_back(g);
      c.oracle_evaluations.push_back(got.oracle_evaluations);
      c.wall_s += got.wall_time_s;
      std::printf("  %+6.2f %%", 100 * g);
    }
    std::printf("\n");
  }
  std::printf(
      "\nregret against a 201-point oracle sweep + golden-section refinement, %d random "
      "tasks, seed %lu (reference: %.1f oracle runs, %.1f ms per task)\n",
      tasks, seed, static_cast<double>(reference_evaluations) / tasks,
      1e3 * reference_wall_s / tasks);
  std::printf("%-44s %8s %8s %8s %10s %12s %9s\n", "strategy", "mean %", "median %", "worst %",
              "within 1 %", "oracle evals", "ms/task");
  for (const Column& c : columns) {
    std::vector<double> v = c.regret;
    std::sort(v.begin(), v.end());
    double mean = 0, evals = 0;
    for (double x : v) mean += x / static_cast<double>(v.size());
    for (long e : c.oracle_evaluations) evals += static_cast<double>(e) / v.size();
    const long within = std::count_if(v.begin(), v.end(), [](double x) { return x <= 0.01; });
    std::printf("%-44s %8.3f %8.3f %8.3f %7ld/%zu %12.1f %9.1f\n", c.name.c_str(), 100 * mean,
                100 * v[v.size() / 2], 100 * v.back(), within, v.size(), evals,
                1e3 * c.wall_s / tasks);
  }
}
