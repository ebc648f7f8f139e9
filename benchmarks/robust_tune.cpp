// Robust tuning over the payload against a dense oracle reference (issue 10's goals):
//   ./build/benchmarks/robust_tune [--tasks 6] [--seed 2] [--measures worst-case,cvar:0.8,mean]
//       [--sampling grid|lhs|sobol] [--samples M] [--strategy surrogate-then-oracle]
//       [--dense 26]
// For each task (θref, Kp, Kd drawn uniformly from the default domain with the seed; Kvc
// tuned in [0, 1e6]; Mt uncertain in [0.25, 0.5]) and each robust measure:
//   reference   the measure over a dense payload grid (--dense points, ends included) of
//               the oracle, minimised over Kvc by a 201-point sweep and a golden-section
//               search (tests/dense_optimum.hpp);
//   reported    tune_robust's robust objective (over its set, searched points included);
//   error       |reported − dense(K)| / dense(K) at the tuned K: does the reported figure
//               describe the whole range?
//   regret      dense(K) / reference − 1;
//   runs        tune_robust's oracle runs (the default surrogate is built once, before).
// Seeds: 1 was used to choose the loop's settings, 2 and above report.
#include <flextune/tune/default_surrogate.hpp>
#include <flextune/tune/robust.hpp>
#include <flextune/util/parallel_for.hpp>

#include "dense_optimum.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <sstream>
#include <string>
#include <vector>

using namespace flextune;

namespace {

// The robust measure of J(Kvc; Mt) over a payload grid, on the oracle: the reference.
class DenseRobust final : public tune::Objective {
 public:
  DenseRobust(const tune::TuneRequest& nominal, const std::vector<double>& payloads,
              tune::RobustObjectiveSpec spec)
      : Objective({"kvc"}), spec_(spec) {
    for (double mt : payloads) {
      plant::ArmParams arm = nominal.arm;
      arm.payload_mass_kg = mt;
      tune::Task task = nominal.task;
      task.payload_mass_kg = mt;
      oracles_.push_back(std::make_unique<tune::OracleObjective>(arm, task, nominal.gains));
    }
  }
  tune::Evaluation evaluate(const double* kvc) const override {
    count();
    std::vector<tune::Evaluation> each(oracles_.size());
    util::parallel_for(oracles_.size(), 0,
                       [&](std::size_t i) { each[i] = oracles_[i]->evaluate(kvc); });
    tune::Evaluation out;
    std::vector<double> values;
    for (const auto& e : each) {
      if (!e.feasible) {
        out.objective = INFINITY;
        return out;
      }
      values.push_back(e.objective);
    }
    out.feasible = true;
    out.objective = spec_.aggregate(values);
    return out;
  }

 private:
  tune::RobustObjectiveSpec spec_;
  std::vector<std::unique_ptr<tune::OracleObjective>> oracles_;
};

struct Column {
  tune::RobustObjectiveSpec spec;
  std::vector<double> error, regret;
  std::vector<long> runs;
  double wall_s = 0;
};

void summarise(const char* what, std::vector<double> v, double scale, const char* unit) {
  std::sort(v.begin(), v.end());
  double mean = 0;
  for (double x : v) mean += x / static_cast<double>(v.size());
  std::printf("  %-8s mean %8.3f%s  worst %8.3f%s\n", what, scale * mean, unit, scale * v.back(),
              unit);
}

}  // namespace

int main(int argc, char** argv) {
  int tasks = 6, samples = 0, dense = 26;
  unsigned long seed = 2;
  std::string measures = "worst-case,cvar:0.8,mean", sampling = "grid",
              strategy = "surrogate-then-oracle";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    if (a == "--tasks" && has_value) {
      tasks = std::max(1, std::atoi(argv[++i]));
    } else if (a == "--seed" && has_value) {
      seed = std::strtoul(argv[++i], nullptr, 10);
    } else if (a == "--measures" && has_value) {
      measures = argv[++i];
    } else if (a == "--sampling" && has_value) {
      sampling = argv[++i];
    } else if (a == "--samples" && has_value) {
      samples = std::atoi(argv[++i]);
    } else if (a == "--strategy" && has_value) {
      strategy = argv[++i];
    } else if (a == "--dense" && has_value) {
      dense = std::max(2, std::atoi(argv[++i]));
    } else {
      std::fprintf(stderr, "unknown argument %s (see the comment at the top)\n", a.c_str());
      return 2;
    }
  }
  std::vector<Column> columns;
  {
    std::stringstream list(measures);
    std::string item;
    while (std::getline(list, item, ',')) {
      Column c;
      c.spec = tune::parse_robust_measure(item);
      columns.push_back(c);
    }
  }
  const tune::DefaultSurrogate built = tune::default_surrogate({});
  std::vector<double> payloads;
  for (int k = 0; k < dense; ++k) payloads.push_back(0.25 + 0.25 * k / (dense - 1));

  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0, 1);
  for (int k = 0; k < tasks; ++k) {
    tune::RobustRequest r;
    const double theta_deg = 5 + 20 * unit(rng);
    r.nominal.task.theta_ref_rad = theta_deg * M_PI / 180;
    r.nominal.task.payload_mass_kg = 0.375;
    r.nominal.task.gains.kp_V_per_rad = 300 + 500 * unit(rng);
    r.nominal.task.gains.kd_V_s_per_rad = 100 + 300 * unit(rng);
    r.nominal.arm.payload_mass_kg = 0.375;
    r.nominal.strategy = tune::parse_strategy(strategy);
    r.nominal.model = &built.model;
    r.uncertainty.parameters = {{"payload_kg", 0.25, 0.5}};
    r.uncertainty.sampling = tune::parse_sampling(sampling);
    r.uncertainty.samples = samples;
    r.compare_nominal = false;
    r.curve_points = 0;
    std::printf("task %d  %4.1f deg Kp %3.0f Kd %3.0f\n", k, theta_deg,
                r.nominal.task.gains.kp_V_per_rad, r.nominal.task.gains.kd_V_s_per_rad);
    for (Column& c : columns) {
      r.robust = c.spec;
      const DenseRobust reference(r.nominal, payloads, c.spec);
      double kvc_star = 0;
      const double best = flextune_test::dense_kvc_optimum(reference, &kvc_star);
      const tune::RobustSummary got = tune::tune_robust(r);
      const double at_tuned = reference.evaluate(got.tuned.gains.data()).objective;
      const double error = std::fabs(got.robust_objective_oracle - at_tuned) / at_tuned;
      const double regret = got.tuned.feasible ? at_tuned / best - 1 : INFINITY;
      c.error.push_back(error);
      c.regret.push_back(regret);
      c.runs.push_back(got.tuned.oracle_evaluations);
      c.wall_s += got.tuned.wall_time_s;
      std::printf(
          "  %-11s reference Kvc %7.0f J %.5e | tuned Kvc %7.0f reported %.5e dense %.5e: error "
          "%6.3f %%, regret %6.3f %%, %3ld runs, %zu rounds\n",
          c.spec.name().c_str(), kvc_star, best, got.tuned.gains[0], got.robust_objective_oracle,
          at_tuned, 100 * error, 100 * regret, got.tuned.oracle_evaluations, got.rounds.size());
    }
  }
  std::printf("\n%d tasks, seed %lu, %s sampling (M %d; 0: 10), strategy %s, dense grid %d\n",
              tasks, seed, sampling.c_str(), samples, strategy.c_str(), dense);
  for (const Column& c : columns) {
    std::printf("%s\n", c.spec.name().c_str());
    summarise("error", c.error, 100, " %");
    summarise("regret", c.regret, 100, " %");
    std::vector<double> runs(c.runs.begin(), c.runs.end());
    summarise("runs", runs, 1, "  ");
    std::printf("  wall     %.1f ms per task\n", 1e3 * c.wall_s / tasks);
  }
}
