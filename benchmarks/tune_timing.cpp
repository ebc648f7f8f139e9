// End-to-end cost of finding Kvc on the default task, every strategy measured in one run
// with the criterion it reached, and their speed-ups over the 40-point sweep:
//   ./build/benchmarks/tune_timing [repetitions=5]
// plus the cost of one criterion evaluation, oracle against surrogate. The default
// surrogate is built (or loaded from the cache) first and not counted.
#include <flextune/tune/default_surrogate.hpp>
#include <flextune/tune/tune.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

using namespace flextune;
using clock_type = std::chrono::steady_clock;

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

int main(int argc, char** argv) {
  const int repetitions = argc > 1 ? std::max(1, std::atoi(argv[1])) : 5;
  const tune::DefaultSurrogate built = tune::default_surrogate({});
  std::printf("default surrogate: %s (%s, %.2f s)\n", built.model_path.c_str(),
              built.from_cache ? "from cache" : "built", built.build_time_s);

  tune::TuneRequest request;  // 24°, 0.5 kg, Kp 600, Kd 400, Kvc in [0, 1e6]
  request.model = &built.model;

  // One criterion evaluation.
  const tune::OracleObjective oracle(request.arm, request.task, {"kvc"});
  const tune::SurrogateObjective network(built.model, request.task, {"kvc"});
  std::vector<double> oracle_s, network_s;
  double sink = 0;
  for (int r = 0; r < repetitions * 4; ++r) {
    const double k = 1e5 + 2e4 * r;
    auto t0 = clock_type::now();
    sink += oracle.evaluate(&k).objective;
    oracle_s.push_back(std::chrono::duration<double>(clock_type::now() - t0).count());
    const int inner = 100000;
    t0 = clock_type::now();
    for (int i = 0; i < inner; ++i) {
      const double kk = k + i;
      sink += network.evaluate(&kk).objective;
    }
    network_s.push_back(std::chrono::duration<double>(clock_type::now() - t0).count() / inner);
  }
  const double one_oracle = median(oracle_s), one_network = median(network_s);
  std::printf("one evaluation: oracle %.3f ms, surrogate %.1f ns: surrogate %.0fx cheaper\n",
              one_oracle * 1e3, one_network * 1e9, one_oracle / one_network);

  struct Row {
    const char* strategy;
    double time_s, objective, kvc;
    long oracle_evals, surrogate_evals;
  };
  std::vector<Row> rows;
  for (const char* strategy : {"sweep", "oracle", "surrogate", "surrogate-then-oracle"}) {
    request.strategy = flextune::tune::parse_strategy(strategy);
    request.sweep_points = 40;
    std::vector<double> times;
    tune::TuneSummary r;
    for (int k = 0; k < repetitions; ++k) {
      r = tune::tune(request);
      times.push_back(r.wall_time_s);
    }
    rows.push_back({strategy, median(times), r.objective_oracle, r.kvc, r.oracle_evaluations,
                    r.surrogate_evaluations});
  }
  std::printf("\n%-22s %10s %12s %10s %8s %10s %9s\n", "strategy", "Kvc", "C oracle", "time",
              "oracle", "surrogate", "vs sweep");
  for (const Row& r : rows) {
    std::printf("%-22s %10.0f %12.5e %8.2f ms %8ld %10ld %8.1fx\n", r.strategy, r.kvc, r.objective,
                r.time_s * 1e3, r.oracle_evals, r.surrogate_evals, rows[0].time_s / r.time_s);
  }
  std::printf(
      "(median of %d runs; 'vs sweep' = 40-point oracle sweep time / strategy time; "
      "surrogate times include their oracle verification)\n",
      repetitions);
  return sink == 12345.0;  // keeps the evaluations observable
}
