// Tuning three gains to time-domain requirements (issue 9's goal), against a dense oracle
// reference:
//   ./build/benchmarks/tune_requirements [--problems 12] [--seed 7] [--reference-runs 2000]
//       [--oracle-budgets 30,60,120,240] [--no-surrogate] [--threads 2]
//       [--problems-file F] [--penalty 10] [--corrections 8] [--refine-budget 24]
//       [--only K] [--verbose] [--learn] [--learn-model committee|kriging]
// --learn adds the learn strategy (its automatic budget: 40 runs per gain), and for it the
// runs until its best accepted run was first within 1 % of J*;
// --oracle-budgets none skips the oracle strategy; --only K runs the strategies on problem K
// alone (the set is still drawn whole, so K is the same problem as in a full run).
// --problems-file keeps the drawn problems and their reference in F (JSON) and reads them
// from there when F exists and was made with the same seed, count and reference runs:
// settings can then be compared without recomputing the reference.
// Each problem: θref ~ U[5, 25] deg, Mt ~ U[0.25, 0.5] kg; Kp ∈ [300, 800], Kd ∈ [100, 400],
// Kvc ∈ [0, 1e6] tuned for the criterion under settling_time_s, overshoot_percent and
// peak_abs_command_V bounds. The bounds are drawn from the unconstrained optimum's own
// metrics m*. Even problems minimise the criterion (which favours a slow joint): settling
// m*·U(0.4, 1.2); overshoot with probability 1/2 tight U(0.02, 0.3) %, else loose U(2, 5) %;
// peak |u|, which is Kp·θref at t = 0, a cap on Kp at U(0.2, 1) of its range. Odd problems
// minimise ITAE (a fast joint that overshoots): settling m*·U(0.9, 1.5); overshoot tight
// m*·U(0.3, 0.9) or loose U(2, 5) %; the Kp cap at U(0.4, 1) of its range. About half are active at
// the constrained optimum (the benchmark counts them); a problem without a feasible design is drawn
// again. Reference J*: the better of penalised DIRECT-L and ISRES, each with reference-runs oracle
// runs, both followed by a 300-run COBYLA polish under the constraints. Reported per strategy:
// designs that violate a requirement on an independent oracle run at the returned gains (must be
// 0), regret J/J* − 1 (mean, worst), oracle evaluations.
#include <flextune/io/atomic_file.hpp>
#include <flextune/tune/default_surrogate.hpp>
#include <flextune/tune/tune.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

using namespace flextune;

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;
const std::vector<std::string> kGains = {"kp", "kd", "kvc"};
const std::vector<double> kLower = {300, 100, 0}, kUpper = {800, 400, 1e6};
const std::vector<sim::Metric> kRequirementMetrics = {
    sim::Metric::settling_time_s, sim::Metric::overshoot_percent, sim::Metric::peak_abs_command_V};
constexpr std::size_t kRequirements = 3;

struct Problem {
  tune::TuneRequest request;  // task, gains, bounds, requirements; strategy set per run
  double reference = 0;       // J*
  std::vector<double> reference_gains;
  std::vector<bool> active;  // per requirement: margin at the reference < 1 % of the bound
  long reference_runs = 0;
  std::vector<double> free_metrics;  // at the unconstrained optimum
};

tune::MinimizeResult reference_search(const tune::OracleObjective& oracle,
                                      const std::vector<double>& bounds, tune::Optimizer global,
                                      int runs) {
  tune::MinimizeOptions o;
  o.optimizer = global;
  o.lower = kLower;
  o.upper = kUpper;
  o.log_offset = {0, 0, 1e4};
  o.requirement_bounds = bounds;
  o.max_evaluations = runs;
  o.x_tolerance = 1e-6;
  tune::MinimizeResult r = tune::minimize(oracle, o);
  if (r.x.empty() || !std::isfinite(r.violation)) return r;
  tune::MinimizeOptions p = o;
  p.optimizer = bounds.empty() ? tune::Optimizer::bobyqa : tune::Optimizer::cobyla;
  p.start = r.x;
  p.max_evaluations = 300;
  p.initial_step = 0.01;
  p.x_tolerance = 1e-7;
  tune::MinimizeResult q = tune::minimize(oracle, p);
  q.evaluations += r.evaluations;
  if (q.feasible && (!r.feasible || q.objective < r.objective)) return q;
  r.evaluations = q.evaluations;
  return r;
}

Problem draw_once(std::mt19937_64& rng, int reference_runs, sim::Metric objective) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Problem p;
  tune::TuneRequest& r = p.request;
  r.task.theta_ref_rad = (5 + 20 * u(rng)) * kDeg;
  r.task.payload_mass_kg = 0.25 + 0.25 * u(rng);
  r.gains = kGains;
  r.lower = kLower;
  r.upper = kUpper;
  r.objective = {{objective, 1.0}};
  // The unconstrained optimum's metrics set the scale of the settling bound.
  const tune::OracleObjective free_oracle(r.arm, r.task, kGains, "mpid", {}, r.objective,
                                          kRequirementMetrics);
  const tune::OracleObjective plain(r.arm, r.task, kGains, "mpid", {}, r.objective);
  const tune::MinimizeResult free_best =
      reference_search(plain, {}, tune::Optimizer::direct_l, reference_runs / 2);
  const tune::Evaluation m = free_oracle.evaluate(free_best.x.data());
  p.reference_runs += free_best.evaluations + 1;
  const double theta_ref = r.task.theta_ref_rad;
  // The criterion favours a slow joint (a settling bound below its m* is active); ITAE a
  // fast one, which overshoots and commands Kp·θref at t = 0 (overshoot and peak |u| bounds
  // below its m* are active).
  const bool slow = objective == sim::Metric::criterion;
  const double settling =
      m.requirement_values[0] * (slow ? 0.4 + 0.8 * u(rng) : 0.9 + 0.6 * u(rng));
  const double overshoot =
      u(rng) < 0.5 ? (slow ? 0.02 + 0.28 * u(rng) : m.requirement_values[1] * (0.3 + 0.6 * u(rng)))
                   : 2.0 + 3.0 * u(rng);
  // |u(0)| = Kp·θref: the bound caps Kp somewhere in its range.
  const double peak = theta_ref * (kLower[0] + (slow ? 0.2 + 0.8 * u(rng) : 0.4 + 0.6 * u(rng)) *
                                                   (kUpper[0] - kLower[0]));
  r.requirements = {{"settling_time_s", settling},
                    {"overshoot_percent", overshoot},
                    {"peak_abs_command_V", peak}};
  p.free_metrics = m.requirement_values;
  std::vector<double> bounds;
  for (const auto& q : r.requirements) bounds.push_back(q.upper_bound);
  const tune::OracleObjective oracle(r.arm, r.task, kGains, "mpid", {}, r.objective,
                                     kRequirementMetrics);
  tune::MinimizeResult best =
      reference_search(oracle, bounds, tune::Optimizer::direct_l, reference_runs);
  const tune::MinimizeResult isres =
      reference_search(oracle, bounds, tune::Optimizer::isres, reference_runs);
  p.reference_runs += best.evaluations + isres.evaluations;
  if (isres.feasible && (!best.feasible || isres.objective < best.objective)) best = isres;
  p.reference = best.feasible ? best.objective : INFINITY;
  p.reference_gains = best.x;
  for (std::size_t j = 0; j < kRequirements && best.feasible; ++j) {
    p.active.push_back(bounds[j] - best.requirement_values[j] < 0.01 * std::fabs(bounds[j]));
  }
  return p;
}

Problem draw_problem(std::mt19937_64& rng, int reference_runs, sim::Metric objective) {
  long runs = 0;
  while (true) {
    Problem p = draw_once(rng, reference_runs, objective);
    runs += p.reference_runs;
    p.reference_runs = runs;
    if (std::isfinite(p.reference)) return p;
  }
}

nlohmann::json to_json(const std::vector<Problem>& set) {
  nlohmann::json a = nlohmann::json::array();
  for (const Problem& p : set) {
    nlohmann::json req = nlohmann::json::array();
    for (const auto& r : p.request.requirements) req.push_back({r.metric, r.upper_bound});
    a.push_back({{"theta_ref_rad", p.request.task.theta_ref_rad},
                 {"payload_kg", p.request.task.payload_mass_kg},
                 {"objective", std::string(sim::metric_name(p.request.objective[0].metric))},
                 {"requirements", req},
                 {"reference", p.reference},
                 {"reference_gains", p.reference_gains},
                 {"active", p.active},
                 {"reference_runs", p.reference_runs},
                 {"free_metrics", p.free_metrics}});
  }
  return a;
}

std::vector<Problem> from_json(const nlohmann::json& a) {
  std::vector<Problem> set;
  for (const auto& j : a) {
    Problem p;
    tune::TuneRequest& r = p.request;
    r.task.theta_ref_rad = j.at("theta_ref_rad");
    r.task.payload_mass_kg = j.at("payload_kg");
    r.gains = kGains;
    r.lower = kLower;
    r.upper = kUpper;
    r.objective = {{sim::parse_metric(j.at("objective").get<std::string>()), 1.0}};
    for (const auto& q : j.at("requirements")) r.requirements.push_back({q.at(0), q.at(1)});
    p.reference = j.at("reference");
    p.reference_gains = j.at("reference_gains").get<std::vector<double>>();
    p.active = j.at("active").get<std::vector<bool>>();
    p.reference_runs = j.at("reference_runs");
    p.free_metrics = j.at("free_metrics").get<std::vector<double>>();
    set.push_back(p);
  }
  return set;
}

struct Outcome {
  bool claimed_feasible = false, violates = false;
  double regret = INFINITY;
  long oracle_evaluations = 0;
  double runs_to_one_percent = INFINITY;  // learn: runs until its best was within 1 % of J*
};

// An independent check: a fresh oracle at the returned gains.
Outcome judge(const Problem& p, const tune::TuneSummary& s) {
  Outcome o;
  o.claimed_feasible = s.feasible;
  o.oracle_evaluations = s.oracle_evaluations;
  const tune::OracleObjective oracle(p.request.arm, p.request.task, kGains, "mpid", {},
                                     p.request.objective, kRequirementMetrics);
  const tune::Evaluation e = oracle.evaluate(s.gains.data());
  bool holds = e.feasible;
  for (std::size_t j = 0; j < kRequirements; ++j) {
    holds = holds && e.requirement_values[j] <= p.request.requirements[j].upper_bound;
  }
  o.violates = s.feasible && !holds;
  if (s.feasible) o.regret = e.objective / p.reference - 1;
  return o;
}

void print_row(const std::string& name, const std::vector<Outcome>& outcomes) {
  int violations = 0, infeasible = 0;
  double sum = 0, worst = 0;
  long evals = 0, max_evals = 0;
  for (const auto& o : outcomes) {
    violations += o.violates;
    infeasible += !o.claimed_feasible;
    if (o.claimed_feasible) {
      sum += o.regret;
      worst = std::max(worst, o.regret);
    }
    evals += o.oracle_evaluations;
    max_evals = std::max(max_evals, o.oracle_evaluations);
  }
  const int feasible = static_cast<int>(outcomes.size()) - infeasible;
  std::printf("%-34s %10d %10d %9.3f %% %9.3f %% %8.1f %6ld\n", name.c_str(), violations,
              infeasible, feasible > 0 ? 100 * sum / feasible : NAN, 100 * worst,
              static_cast<double>(evals) / outcomes.size(), max_evals);
}

template <class Job>
void parallel(int count, unsigned threads, const Job& job) {
  std::atomic<int> next{0};
  std::vector<std::thread> pool;
  for (unsigned t = 0; t < threads; ++t) {
    pool.emplace_back([&] {
      for (int i = next++; i < count; i = next++) job(i);
    });
  }
  for (auto& t : pool) t.join();
}

}  // namespace

int main(int argc, char** argv) {
  int problems = 12, reference_runs = 2000;
  unsigned long seed = 7;
  unsigned threads = 2;
  std::vector<int> budgets = {30, 60, 120, 240};
  std::string problems_file;
  bool surrogates = true, verbose = false, learn = false;
  tune::LearnModel learn_model = tune::TuneRequest{}.learn_model;
  int only = -1;
  double penalty = tune::MinimizeOptions{}.violation_penalty;
  int corrections = tune::TuneRequest{}.corrections, refine_budget = 0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    if (a == "--problems" && has_value) {
      problems = std::max(1, std::atoi(argv[++i]));
    } else if (a == "--seed" && has_value) {
      seed = std::strtoul(argv[++i], nullptr, 10);
    } else if (a == "--reference-runs" && has_value) {
      reference_runs = std::max(100, std::atoi(argv[++i]));
    } else if (a == "--threads" && has_value) {
      threads = static_cast<unsigned>(std::max(1, std::atoi(argv[++i])));
    } else if (a == "--verbose") {
      verbose = true;
    } else if (a == "--learn") {
      learn = true;
    } else if (a == "--learn-model" && has_value) {
      try {
        learn_model = tune::learn_model_from_name(argv[++i]);
      } catch (const std::invalid_argument& e) {
        std::fprintf(stderr, "--learn-model: %s\n", e.what());
        return 2;
      }
    } else if (a == "--no-surrogate") {
      surrogates = false;
    } else if (a == "--problems-file" && has_value) {
      problems_file = argv[++i];
    } else if (a == "--penalty" && has_value) {
      penalty = std::atof(argv[++i]);
    } else if (a == "--corrections" && has_value) {
      corrections = std::atoi(argv[++i]);
    } else if (a == "--refine-budget" && has_value) {
      refine_budget = std::atoi(argv[++i]);
    } else if (a == "--only" && has_value) {
      only = std::atoi(argv[++i]);
    } else if (a == "--oracle-budgets" && has_value) {
      budgets.clear();
      if (std::strcmp(argv[i + 1], "none") == 0) {
        ++i;
        continue;
      }
      std::stringstream list(argv[++i]);
      for (std::string b; std::getline(list, b, ',');) budgets.push_back(std::atoi(b.c_str()));
    } else {
      std::fprintf(stderr, "unknown argument %s (see the comment at the top)\n", a.c_str());
      return 2;
    }
  }
  std::mt19937_64 rng(seed);
  std::vector<Problem> set;
  std::vector<std::mt19937_64> rngs;
  for (int k = 0; k < problems; ++k) rngs.emplace_back(rng());
  const nlohmann::json key = {
      {"seed", seed}, {"problems", problems}, {"reference_runs", reference_runs}};
  if (!problems_file.empty() && std::filesystem::exists(problems_file)) {
    std::ifstream in(problems_file);
    const nlohmann::json saved = nlohmann::json::parse(in);
    if (saved.at("key") == key) set = from_json(saved.at("problems"));
  }
  if (set.empty()) {
    set.resize(problems);
    parallel(problems, threads, [&](int k) {
      set[k] = draw_problem(rngs[k], reference_runs,
                            k % 2 == 0 ? sim::Metric::criterion : sim::Metric::itae_error);
    });
    if (!problems_file.empty()) {
      io::write_file_atomically(problems_file,
                                nlohmann::json{{"key", key}, {"problems", to_json(set)}}.dump(1));
    }
  }
  if (only >= problems) {
    std::fprintf(stderr, "--only %d: the set has problems 0..%d\n", only, problems - 1);
    return 2;
  }
  if (only >= 0) {
    set = {set[static_cast<std::size_t>(only)]};
    problems = 1;
  }
  int active = 0, total = 0;
  for (int k = 0; k < problems; ++k) {
    const Problem& p = set[k];
    std::printf("problem %2d: %s, %5.2f deg %4.2f kg; bounds", k,
                std::string(sim::metric_name(p.request.objective[0].metric)).c_str(),
                p.request.task.theta_ref_rad / kDeg, p.request.task.payload_mass_kg);
    for (std::size_t j = 0; j < kRequirements; ++j) {
      std::printf(" %s<=%.4g%s", p.request.requirements[j].metric.c_str(),
                  p.request.requirements[j].upper_bound,
                  j < p.active.size() && p.active[j] ? "*" : "");
      if (j < p.active.size()) active += p.active[j], ++total;
    }
    std::printf(" (free optimum");
    for (double v : p.free_metrics) std::printf(" %.4g", v);
    std::printf("); J* %.5g at kp %.1f kd %.1f kvc %.0f (%ld runs)\n", p.reference,
                p.reference_gains[0], p.reference_gains[1], p.reference_gains[2], p.reference_runs);
  }
  std::printf("(* active at the reference: %d of %d requirements)\n\n", active, total);
  std::printf("%-34s %10s %10s %11s %11s %8s %6s\n", "strategy", "violating", "infeasible",
              "mean regret", "worst", "evals", "max");
  for (int budget : budgets) {
    std::vector<Outcome> outcomes(problems);
    parallel(problems, threads, [&](int k) {
      tune::TuneRequest r = set[k].request;
      r.strategy = tune::Strategy::oracle;
      r.oracle_budget = budget;
      r.oracle_polish_budget = budget / 3;
      r.violation_penalty = penalty;
      outcomes[k] = judge(set[k], tune::tune(r));
    });
    print_row("oracle, budget " + std::to_string(budget), outcomes);
  }
  if (learn) {
    std::vector<Outcome> outcomes(problems);
    parallel(problems, threads, [&](int k) {
      tune::TuneRequest r = set[k].request;
      r.strategy = tune::Strategy::learn;
      r.learn_model = learn_model;
      const tune::TuneSummary summary = tune::tune(r);
      outcomes[k] = judge(set[k], summary);
      const std::vector<double>& best = summary.learn->best_after;
      for (std::size_t j = 0; j < best.size(); ++j) {
        if (best[j] <= 1.01 * set[k].reference) {
          outcomes[k].runs_to_one_percent = static_cast<double>(j + 1);
          break;
        }
      }
      if (verbose) {
        static std::mutex m;
        std::lock_guard<std::mutex> lock(m);
        std::printf(
            "--- problem %2d, learn: regret %+.3f %%, %s, %ld runs, first within 1 %% "
            "after %.0f, stopped %s\n",
            k, 100 * outcomes[k].regret, summary.feasible ? "feasible" : "infeasible",
            summary.oracle_evaluations, outcomes[k].runs_to_one_percent,
            std::string(tune::learn_stop_name(summary.learn->stop)).c_str());
      }
    });
    print_row("learn (" + std::string(tune::learn_model_name(learn_model)) + ")", outcomes);
    int reached = 0, within = 0;
    double sum = 0, worst = 0;
    for (const Outcome& o : outcomes) {
      within += o.claimed_feasible && o.regret <= 0.01;
      if (!std::isfinite(o.runs_to_one_percent)) continue;
      ++reached;
      sum += o.runs_to_one_percent;
      worst = std::max(worst, o.runs_to_one_percent);
    }
    std::printf(
        "learn: within 1 %% of J* at the end on %d of %d; its best first within 1 %% on %d, "
        "after %.1f runs mean, %.0f worst (over those %d)\n",
        within, problems, reached, reached > 0 ? sum / reached : NAN, worst, reached);
  }
  if (surrogates) {
    // One default surrogate for every problem: the default domain, with an output for each
    // objective and requirement metric of the set.
    tune::DefaultSurrogateOptions so;
    so.outputs = {"itae_error", "settling_time_s", "overshoot_percent", "peak_abs_command_V"};
    const tune::DefaultSurrogate built = tune::default_surrogate(so);
    std::printf("(default surrogate with outputs: %s, %.1f s)\n",
                built.from_cache ? "from its cache" : "built", built.build_time_s);
    for (tune::Strategy strategy :
         {tune::Strategy::surrogate, tune::Strategy::surrogate_then_oracle}) {
      std::vector<Outcome> outcomes(problems);
      parallel(problems, threads, [&](int k) {
        tune::TuneRequest r = set[k].request;
        r.strategy = strategy;
        r.model = &built.model;
        r.violation_penalty = penalty;
        r.corrections = corrections;
        r.refine_budget = refine_budget;
        const tune::TuneSummary summary = tune::tune(r);
        outcomes[k] = judge(set[k], summary);
        if (verbose) {
          static std::mutex m;
          std::lock_guard<std::mutex> lock(m);
          std::printf("--- problem %d, %s (J* %.5g)\n%s", k,
                      std::string(tune::strategy_name(strategy)).c_str(), set[k].reference,
                      summary.full_report().c_str());
        }
      });
      print_row(std::string(tune::strategy_name(strategy)), outcomes);
    }
  }
  return 0;
}
