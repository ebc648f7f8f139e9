// The learning loop's cost on one gain (issue 11): oracle runs to an answer within 1 % of
// a dense reference, over random tasks, every oracle run counted.
//   ./build/benchmarks/learn_loop [--tasks 24] [--seed 11] [--batch 1] [--members 8]
//       [--hidden 8] [--anchor 1e-3] [--tolerance 1e-3] [--initial 0] [--cold]
//       [--budget 30] [--threads 0] [--references FILE] [--verbose] [--compare]
//       [--model committee|kriging]
// Tasks (θref, Mt, Kp, Kd) are drawn as benchmarks/tune_regret draws them; the reference is
// tests/dense_optimum.hpp's (a 201-point sweep refined by golden section: ~230 runs).
// Reported per task: the regret C/C* − 1 at the loop's answer, the runs it spent before it
// stopped (what a user pays: it does not know C*), the runs after which its best was first
// within 1 %, and why it stopped; then mean and worst over the tasks. --compare adds the
// other strategies through tune() on the same tasks, each oracle run recorded: `oracle`
// (DIRECT-L + BOBYQA, 16 runs), `surrogate-then-oracle` with the default surrogate (its
// 400 data-set runs counted, as on a new plant) and `sweep` (40 points). --threads sets
// the committee's threads (0: every core; the answer is the same); --references FILE keeps
// each task's dense reference (read from FILE, appended to it; a line is used only for the
// task it was made for) so that another run on the seed does not repeat its sweep (the
// figures are the same).
#include <flextune/tune/default_surrogate.hpp>
#include <flextune/tune/learn.hpp>
#include <flextune/tune/tune.hpp>

#include "dense_optimum.hpp"
#include "random_task.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

using namespace flextune;

namespace {

// The oracle, with the best settled criterion after each run recorded.
class Recorder final : public tune::Objective {
 public:
  explicit Recorder(const tune::Objective& inner) : Objective(inner.gain_names()), inner_(inner) {}
  tune::Evaluation evaluate(const double* g) const override {
    count();
    tune::Evaluation e = inner_.evaluate(g);
    const double best = best_.empty() ? INFINITY : best_.back();
    best_.push_back(e.feasible ? std::min(best, e.objective) : best);
    return e;
  }
  // Runs until the best is within 1 % of c_star (+inf: never).
  double runs_to(double c_star) const {
    for (std::size_t k = 0; k < best_.size(); ++k) {
      if (best_[k] <= 1.01 * c_star) return static_cast<double>(k + 1);
    }
    return INFINITY;
  }

 private:
  const tune::Objective& inner_;
  mutable std::vector<double> best_;
};

struct Other {
  std::string name;
  tune::Strategy strategy;
  long extra_runs = 0;  // oracle runs before the tuning (the surrogate's data set)
  std::vector<double> to_one_percent, spent, regret;
};

}  // namespace

int main(int argc, char** argv) {
  int tasks = 24, budget = 30;
  unsigned long seed = 11;
  bool verbose = false, compare = false;
  int only = -1;               // run only this task (the others are drawn and skipped)
  std::string reference_file;  // the dense references, kept between runs of the benchmark
  tune::LearnOptions learn;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool v = i + 1 < argc;
    if (a == "--tasks" && v) {
      tasks = std::max(1, std::atoi(argv[++i]));
    } else if (a == "--seed" && v) {
      seed = std::strtoul(argv[++i], nullptr, 10);
    } else if (a == "--batch" && v) {
      learn.batch = std::atoi(argv[++i]);
    } else if (a == "--members" && v) {
      learn.committee.members = std::atoi(argv[++i]);
    } else if (a == "--hidden" && v) {
      learn.committee.hidden = {std::atoi(argv[++i])};
    } else if (a == "--anchor" && v) {
      learn.committee.anchor_weight = std::atof(argv[++i]);
    } else if (a == "--prior" && v) {
      learn.committee.prior_scale = std::atof(argv[++i]);
    } else if (a == "--tolerance" && v) {
      learn.improvement_tolerance = std::atof(argv[++i]);
    } else if (a == "--initial" && v) {
      learn.initial_points = std::atoi(argv[++i]);
    } else if (a == "--budget" && v) {
      budget = std::atoi(argv[++i]);
    } else if (a == "--model" && v) {
      try {
        learn.model = tune::learn_model_from_name(argv[++i]);
      } catch (const std::invalid_argument& e) {
        std::fprintf(stderr, "--model: %s\n", e.what());
        return 2;
      }
    } else if (a == "--nugget" && v) {
      learn.kriging.nugget = std::atof(argv[++i]);
    } else if (a == "--cold") {
      learn.warm_start = false;
    } else if (a == "--threads" && v) {
      learn.committee.threads = static_cast<unsigned>(std::atoi(argv[++i]));
    } else if (a == "--references" && v) {
      reference_file = argv[++i];
    } else if (a == "--only" && v) {
      only = std::atoi(argv[++i]);
    } else if (a == "--compare") {
      compare = true;
    } else if (a == "--verbose") {
      verbose = true;
    } else {
      std::fprintf(stderr, "unknown argument %s (see the comment at the top)\n", a.c_str());
      return 2;
    }
  }
  learn.budget = budget;
  const tune::TuneRequest defaults;
  learn.lower = defaults.lower;
  learn.upper = defaults.upper;
  learn.log_offset = {defaults.kvc_log_offset};
  try {
    learn.validate(1);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  }

  std::vector<Other> others;
  surrogate::Model model;
  if (compare) {
    others.push_back({"oracle", tune::Strategy::oracle, 0, {}, {}, {}});
    const tune::DefaultSurrogate built = tune::default_surrogate({});
    model = built.model;
    const long data_runs = 400;  // the default surrogate's data set (default_surrogate.hpp)
    others.push_back({"surrogate-then-oracle (+400 data-set runs)",
                      tune::Strategy::surrogate_then_oracle,
                      data_runs,
                      {},
                      {},
                      {}});
    others.push_back({"sweep (40 points)", tune::Strategy::sweep, 0, {}, {}, {}});
  }
  // The dense reference of each task, read from and appended to --references: a task's
  // reference is the same each time (~230 runs of the deterministic oracle), so a second run
  // of the benchmark on the seed need not repeat it. A line is used only for the task it
  // was made for: its θref, Mt, Kp and Kd, exact (another seed, a changed task draw or a
  // hand-edited line for another task is swept again, not read).
  const auto task_key = [](const tune::Task& t) {
    char text[128];
    std::snprintf(text, sizeof text, "%.17g %.17g %.17g %.17g", t.theta_ref_rad, t.payload_mass_kg,
                  t.gains.kp_V_per_rad, t.gains.kd_V_s_per_rad);
    return std::string(text);
  };
  std::map<std::string, std::pair<double, double>> references;
  if (!reference_file.empty()) {
    std::ifstream in(reference_file);
    unsigned long s = 0;
    int t = 0;
    tune::Task task;
    double c = 0, k = 0;
    while (in >> s >> t >> task.theta_ref_rad >> task.payload_mass_kg >> task.gains.kp_V_per_rad >>
           task.gains.kd_V_s_per_rad >> c >> k) {
      references[task_key(task)] = {c, k};
    }
  }
  std::mt19937_64 rng(seed);
  std::vector<double> regret, spent, to_one_percent;
  int within = 0;
  double wall_s = 0;
  for (int k = 0; k < tasks; ++k) {
    tune::TuneRequest base;
    double theta_deg = 0;
    base.task = flextune_bench::random_task(rng, &theta_deg);
    if (only >= 0 && k != only) continue;
    const tune::OracleObjective oracle(base.arm, base.task, {"kvc"}, base.law,
                                       base.simulation_options());
    double kvc_star = 0, c_star = 0;
    const auto known = references.find(task_key(base.task));
    if (known != references.end()) {
      c_star = known->second.first;
      kvc_star = known->second.second;
    } else {
      c_star = flextune_test::dense_kvc_optimum(oracle, &kvc_star);
      if (!reference_file.empty()) {
        std::FILE* out = std::fopen(reference_file.c_str(), "a");
        if (out) {
          std::fprintf(out, "%lu %d %s %.17g %.17g\n", seed, k, task_key(base.task).c_str(), c_star,
                       kvc_star);
          std::fclose(out);
        }
      }
    }
    learn.seed = seed * 1000 + static_cast<unsigned long>(k);
    const tune::OracleObjective counted(base.arm, base.task, {"kvc"}, base.law,
                                        base.simulation_options());
    const auto t0 = std::chrono::steady_clock::now();
    const tune::LearnResult r = tune::learn_minimize(counted, learn);
    wall_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double g =
        r.best.feasible ? r.best.objective / c_star - 1 : std::numeric_limits<double>::infinity();
    int first = -1;
    for (std::size_t j = 0; j < r.best_after.size(); ++j) {
      if (r.best_after[j] <= 1.01 * c_star) {
        first = static_cast<int>(j) + 1;
        break;
      }
    }
    regret.push_back(g);
    spent.push_back(static_cast<double>(counted.evaluations()));
    to_one_percent.push_back(first < 0 ? std::numeric_limits<double>::infinity() : first);
    within += g <= 0.01 ? 1 : 0;
    std::printf(
        "task %2d  %4.1f deg %.2f kg Kp %3.0f Kd %3.0f  Kvc* %7.0f  got %7.0f  regret %+7.3f %%  "
        "runs %2ld  (within 1 %% after %2d)  %s, %d global + %d local\n",
        k, theta_deg, base.task.payload_mass_kg, base.task.gains.kp_V_per_rad,
        base.task.gains.kd_V_s_per_rad, kvc_star, r.best.x.empty() ? NAN : r.best.x[0], 100 * g,
        counted.evaluations(), first, std::string(tune::learn_stop_name(r.stop)).c_str(),
        r.global_steps, r.local_steps);
    for (Other& o : others) {
      tune::TuneRequest request = base;
      request.strategy = o.strategy;
      request.model = &model;
      const Recorder recorded(counted);
      request.custom_oracle = &recorded;
      const tune::TuneSummary got = tune::tune(request);
      o.to_one_percent.push_back(o.extra_runs + recorded.runs_to(c_star));
      o.spent.push_back(static_cast<double>(o.extra_runs + got.oracle_evaluations));
      o.regret.push_back(got.feasible ? got.objective_oracle / c_star - 1 : INFINITY);
    }
    if (verbose) {
      for (double b : r.best_after)
        std::printf("    best %.6e (%.3f %%)\n", b, 100 * (b / c_star - 1));
    }
  }
  auto mean = [](const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x;
    return s / static_cast<double>(v.size());
  };
  auto worst = [](const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()); };
  char model_text[96];
  if (learn.model == tune::LearnModel::kriging) {
    std::snprintf(model_text, sizeof model_text, "kriging, nugget %g", learn.kriging.nugget);
  } else {
    std::snprintf(model_text, sizeof model_text, "committee %d x %d, anchor %g",
                  learn.committee.members, learn.committee.hidden[0],
                  learn.committee.anchor_weight);
  }
  std::printf(
      "\nlearn, %d tasks, seed %lu, batch %d, %s, tolerance %g%s:\n"
      "  regret mean %.3f %%, worst %.3f %%, within 1 %%: %d/%d\n"
      "  oracle runs spent: mean %.2f, worst %.0f; runs until first within 1 %%: mean %.2f, "
      "worst %.0f\n  %.1f ms per task (loop and oracle)\n",
      tasks, seed, learn.batch, model_text, learn.improvement_tolerance,
      learn.warm_start ? "" : ", cold", 100 * mean(regret), 100 * worst(regret), within, tasks,
      mean(spent), worst(spent), mean(to_one_percent), worst(to_one_percent), 1e3 * wall_s / tasks);
  for (const Other& o : others) {
    int ok = 0;
    for (double g : o.regret) ok += g <= 0.01 ? 1 : 0;
    std::printf(
        "%-44s regret mean %.3f %%, worst %.3f %%, within 1 %%: %d/%d; runs spent mean %.1f, "
        "worst %.0f; runs until first within 1 %%: mean %.2f, worst %.0f\n",
        o.name.c_str(), 100 * mean(o.regret), 100 * worst(o.regret), ok, tasks, mean(o.spent),
        worst(o.spent), mean(o.to_one_percent), worst(o.to_one_percent));
  }
}
