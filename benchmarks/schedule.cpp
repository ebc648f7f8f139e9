// The gain schedule's goals (issue 10): a 5 x 6 grid over θref 5:25:5 x Mt 0.25:0.5:0.05
// at Kp 600, Kd 400, Kvc tuned in [0, 1e6]:
//   ./build/benchmarks/schedule [--seed 23] [--tasks 50] [--repeat 3] [--threads 0]
// (a) the schedule's wall time with every oracle verification (the default surrogate loaded
//     from its cache; its one-off build time printed apart), for each refinement policy,
//     with each policy's regret at the grid points against a dense oracle sweep there;
// (b) at --tasks random off-grid tasks drawn with --seed, the regret of the interpolated
//     Kvc, C(interpolated) / C(dense optimum) − 1, in log(Kvc + 2e4) and linearly (the
//     dense optimum is tests/dense_optimum.hpp's: a 201-point sweep and golden section);
// (c) the same grid tuned with the oracle strategy and with the chapter's sweep per point,
//     and the schedule's speed-up over each.
// Wall times are medians of --repeat builds; the load average is printed with them.
#include <flextune/tune/default_surrogate.hpp>
#include <flextune/tune/schedule.hpp>
#include <flextune/tune/study.hpp>
#include <flextune/util/units.hpp>

#include "dense_optimum.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <string>
#include <vector>

using namespace flextune;

namespace {

double load_average() {
  std::ifstream in("/proc/loadavg");
  double load = -1;
  in >> load;
  return load;
}

double dense_optimum(const tune::TuneRequest& base, double theta_deg, double payload_kg,
                     long* runs) {
  tune::Task task = base.task;
  task.theta_ref_rad = util::deg_to_rad(theta_deg);
  task.payload_mass_kg = payload_kg;
  const tune::OracleObjective oracle(base.arm, task, {"kvc"});
  double kvc = 0;
  return flextune_test::dense_kvc_optimum(oracle, &kvc, runs);
}

double oracle_c(const tune::TuneRequest& base, double theta_deg, double payload_kg, double kvc) {
  tune::Task task = base.task;
  task.theta_ref_rad = util::deg_to_rad(theta_deg);
  task.payload_mass_kg = payload_kg;
  const tune::OracleObjective oracle(base.arm, task, {"kvc"});
  const tune::Evaluation e = oracle.evaluate(&kvc);
  return e.feasible ? e.objective : INFINITY;
}

struct Stats {
  double mean = 0, worst = 0;
};
Stats stats(const std::vector<double>& v) {
  Stats s;
  for (double x : v) {
    s.mean += x / static_cast<double>(v.size());
    s.worst = std::max(s.worst, x);
  }
  return s;
}

struct Timed {
  tune::Schedule schedule;
  double median_s = 0;
};

Timed timed_build(const tune::Study& study, const tune::ScheduleGrid& grid,
                  const tune::ScheduleOptions& options, int repeat) {
  Timed t;
  std::vector<double> walls;
  for (int k = 0; k < repeat; ++k) {
    t.schedule = tune::build_schedule(study, grid, options);
    walls.push_back(t.schedule.wall_time_s);
  }
  std::sort(walls.begin(), walls.end());
  t.median_s = walls[walls.size() / 2];
  return t;
}

}  // namespace

int main(int argc, char** argv) {
  unsigned long seed = 23;
  int tasks = 50, repeat = 3;
  unsigned threads = 0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    if (a == "--seed" && has_value) {
      seed = std::strtoul(argv[++i], nullptr, 10);
    } else if (a == "--tasks" && has_value) {
      tasks = std::max(1, std::atoi(argv[++i]));
    } else if (a == "--repeat" && has_value) {
      repeat = std::max(1, std::atoi(argv[++i]));
    } else if (a == "--threads" && has_value) {
      threads = static_cast<unsigned>(std::atoi(argv[++i]));
    } else {
      std::fprintf(stderr, "unknown argument %s (see the comment at the top)\n", a.c_str());
      return 2;
    }
  }
  tune::Study study = tune::parse_study(
      {{"gains", {{"kp", 600}, {"kd", 400}, {"kvc", {{"min", 0}, {"max", 1e6}}}}}}, "benchmark");
  tune::ScheduleGrid grid;
  grid.theta_ref_deg = {"theta_ref_deg", 5, 25, 5};
  grid.payload_kg = {"payload_kg", 0.25, 0.5, 0.05};
  const tune::DefaultSurrogate built =
      tune::default_surrogate(tune::default_surrogate_options(study.request, grid));
  study.request.model = &built.model;
  std::printf("default surrogate: %s in %.2f s (%s)\n",
              built.from_cache ? "loaded from its cache" : "built", built.build_time_s,
              built.model_path.c_str());

  // The dense optimum at every grid point, for the policies' regret there.
  const std::vector<double> th = grid.theta_ref_deg.points(), mt = grid.payload_kg.points();
  std::vector<double> grid_optimum;
  long runs = 0;
  for (double t : th) {
    for (double m : mt) grid_optimum.push_back(dense_optimum(study.request, t, m, &runs));
  }

  tune::ScheduleOptions options;
  options.threads = threads;
  struct Row {
    std::string name;
    Timed timed;
  };
  std::vector<Row> rows;
  const double load_before = load_average();
  rows.push_back({"surrogate-then-oracle, every point", timed_build(study, grid, options, repeat)});
  for (double tol : {0.02, 0.05, 0.1}) {
    tune::ScheduleOptions o = options;
    o.refinement = tune::Refinement::where_disagree;
    o.disagreement_tolerance = tol;
    char name[96];
    std::snprintf(name, sizeof name, "surrogate, refined where |dJ|/J > %g", tol);
    rows.push_back({name, timed_build(study, grid, o, repeat)});
  }
  tune::Study other = study;
  other.request.strategy = tune::Strategy::surrogate;
  rows.push_back({"surrogate alone", timed_build(other, grid, options, repeat)});
  other.request.strategy = tune::Strategy::oracle;
  other.request.model = nullptr;
  rows.push_back({"oracle strategy (16 runs a point)", timed_build(other, grid, options, repeat)});
  other.request.strategy = tune::Strategy::sweep;
  rows.push_back(
      {"sweep per point (40 runs, the chapter)", timed_build(other, grid, options, repeat)});
  const double load_after = load_average();

  std::printf(
      "\n(a, c) the 5 x 6 grid, %u threads, median of %d builds (load average %.2f before, "
      "%.2f after)\n",
      rows[0].timed.schedule.threads, repeat, load_before, load_after);
  std::printf("%-42s %9s %12s %12s %11s %11s %8s\n", "per point", "wall s", "oracle runs",
              "runs/point", "mean reg %", "worst reg %", "refined");
  const double schedule_s = rows[0].timed.median_s;
  for (const Row& r : rows) {
    const tune::Schedule& s = r.timed.schedule;
    std::vector<double> regret;
    std::size_t refined = 0;
    for (std::size_t k = 0; k < s.points.size(); ++k) {
      const tune::SchedulePoint& p = s.points[k];
      regret.push_back(p.feasible ? p.objective_oracle / grid_optimum[k] - 1 : INFINITY);
      refined += p.refined ? 1 : 0;
    }
    const Stats st = stats(regret);
    std::printf("%-42s %9.4f %12ld %12.2f %11.4f %11.4f %8zu\n", r.name.c_str(), r.timed.median_s,
                s.oracle_evaluations, double(s.oracle_evaluations) / double(s.points.size()),
                100 * st.mean, 100 * st.worst, refined);
  }
  std::printf(
      "speed-up of the schedule (every point) over the oracle strategy: %.1fx, over the "
      "sweep: %.1fx\n",
      rows[5].timed.median_s / schedule_s, rows[6].timed.median_s / schedule_s);

  // (b) interpolation at random off-grid tasks, from each surrogate policy's schedule (the
  // first five rows), Kvc in log(Kvc + 2e4) and linearly.
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> theta(5, 25), payload(0.25, 0.5);
  const std::size_t policies = 5;
  std::vector<std::vector<double>> regret_log(policies), regret_linear(policies);
  runs = 0;
  for (int k = 0; k < tasks; ++k) {
    const double t = theta(rng), m = payload(rng);
    const double c_star = dense_optimum(study.request, t, m, &runs);
    for (std::size_t r = 0; r < policies; ++r) {
      tune::Schedule s = rows[r].timed.schedule;
      for (auto [mode, out] : {std::pair{tune::KvcInterpolation::log_offset, &regret_log[r]},
                               {tune::KvcInterpolation::linear, &regret_linear[r]}}) {
        s.kvc_interpolation = mode;
        const double kvc = s.evaluate(t, m).gain("kvc");
        out->push_back(oracle_c(study.request, t, m, kvc) / c_star - 1);
      }
    }
  }
  std::printf(
      "\n(b) interpolated Kvc at %d random tasks (theta_ref U[5, 25] deg, Mt U[0.25, 0.5] kg, "
      "seed %lu) against each task's dense oracle optimum (%.0f runs a task)\n",
      tasks, seed, double(runs) / tasks);
  std::printf("%-42s %22s %22s\n", "schedule", "log(Kvc + 2e4): mean %", "linear: mean %");
  std::printf("%-42s %22s %22s\n", "", "worst %", "worst %");
  for (std::size_t r = 0; r < policies; ++r) {
    const Stats a = stats(regret_log[r]), b = stats(regret_linear[r]);
    std::printf("%-42s %10.4f %11.4f %10.4f %11.4f\n", rows[r].name.c_str(), 100 * a.mean,
                100 * a.worst, 100 * b.mean, 100 * b.worst);
  }
  return 0;
}
