// The MPI farm's cost (docs/scale-out.md). Run alone (P = 1: the threaded path on one
// thread) or under mpirun -np P:
//
//   scale_out [--n 2000] [--seed 1] [--sleep-ms T] [--rank0-schedules-only]
//
// generates an n-pattern data set in memory and prints one JSON line from rank 0: ranks,
// wall_time_s, per-rank process CPU seconds (getrusage) and patterns, and rank 0's farm
// statistics (chunks; CPU seconds of its farm thread handling messages and waiting for
// them, after a warm-up run; the workers' CPU outside the oracle). --sleep-ms
// is the simulated cluster: every evaluation is a sleep of T ms instead of the oracle, so
// that many ranks fit on a few cores and only the schedule costs CPU.
#include <flextune/data/generate.hpp>
#include <flextune/farm/mpi_farm.hpp>

#include <mpi.h>
#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

using namespace flextune;

namespace {

double cpu_s() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

// The simulated oracle: the same rows every time (a stable row, criterion 1), after a sleep.
data::ChunkEvaluator sleeper(double ms) {
  return [ms](const data::GenerateOptions&, const std::vector<std::vector<double>>& points) {
    std::vector<data::PatternResult> out(points.size());
    for (auto& r : out) {
      std::this_thread::sleep_for(std::chrono::duration<double, std::milli>(ms));
      r.stable = true;
      r.criterion = 1;
    }
    return out;
  };
}

}  // namespace

int main(int argc, char** argv) {
  std::size_t n = 2000;
  std::uint64_t seed = 1;
  double sleep_ms = 0;
  bool rank0_evaluates = true;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--n" && i + 1 < argc) {
      n = std::stoul(argv[++i]);
    } else if (a == "--seed" && i + 1 < argc) {
      seed = std::stoull(argv[++i]);
    } else if (a == "--sleep-ms" && i + 1 < argc) {
      sleep_ms = std::stod(argv[++i]);
    } else if (a == "--rank0-schedules-only") {
      rank0_evaluates = false;
    } else {
      std::fprintf(stderr,
                   "usage: scale_out [--n N] [--seed S] [--sleep-ms T] "
                   "[--rank0-schedules-only]\n");
      return 2;
    }
  }
  std::optional<farm::MpiSession> mpi;
  if (farm::launched_by_mpi()) mpi.emplace(&argc, &argv);
  const int rank = mpi ? mpi->rank() : 0;
  const int size = mpi ? mpi->size() : 1;

  data::GenerateOptions o;
  o.n = n;
  o.seed = seed;
  o.threads = 1;
  if (sleep_ms > 0) o.evaluator = sleeper(sleep_ms);
  nlohmann::json report;
  farm::WorkerStats worker;
  std::shared_ptr<farm::MpiFarm> f;
  if (rank == 0) {
    if (size > 1) {
      f = std::make_shared<farm::MpiFarm>();
      o.farm = f;
      o.threads_evaluate = rank0_evaluates;
    }
    // A warm-up run first: Open MPI connects a pair of ranks on its first message, a
    // one-time cost that is not the schedule's.
    farm::FarmStats before;
    if (f) {
      data::GenerateOptions warm = o;
      warm.n = 8 * static_cast<std::size_t>(size);
      (void)data::generate(warm);
      before = f->stats();
    }
    data::GenerateSummary s;
    (void)data::generate(o, {}, &s);
    if (f) f->finish();
    report = {{"ranks", size},
              {"n", n},
              {"sleep_ms", sleep_ms},
              {"rank0_evaluates", rank0_evaluates},
              {"wall_time_s", s.wall_time_s},
              {"patterns_per_rank", s.patterns_per_rank}};
    if (f) {
      report["chunks"] = f->stats().chunks;
      farm::FarmStats st = f->stats();
      st.chunks -= before.chunks;
      st.scheduling_cpu_s -= before.scheduling_cpu_s;
      st.polling_cpu_s -= before.polling_cpu_s;
      report["scheduling_cpu_s"] = st.scheduling_cpu_s;
      report["polling_cpu_s"] = st.polling_cpu_s;
      report["scheduling_cpu_per_chunk_us"] =
          st.chunks ? 1e6 * st.scheduling_cpu_s / static_cast<double>(st.chunks) : 0.0;
    }
  } else {
    (void)farm::serve_worker(o, "", o.evaluator, &worker);
  }
  // Per rank: process CPU, and (workers) CPU outside the evaluations: the farm's overhead.
  const double mine[5] = {cpu_s(), worker.messaging_cpu_s, worker.evaluating_cpu_s,
                          static_cast<double>(worker.patterns), worker.waiting_cpu_s};
  std::vector<double> all(5 * static_cast<std::size_t>(size), 0.0);
  all[0] = mine[0];
  if (mpi) MPI_Gather(mine, 5, MPI_DOUBLE, all.data(), 5, MPI_DOUBLE, 0, MPI_COMM_WORLD);
  if (rank == 0) {
    std::vector<double> cpus, messaging;
    double overhead_s =
        f ? report["scheduling_cpu_s"].get<double>() + report["polling_cpu_s"].get<double>() : 0.0;
    double oracle_s = 0, oracle_patterns = 0, idle_s = 0;
    for (int r = 0; r < size; ++r) {
      cpus.push_back(all[5 * r]);
      if (r > 0) {
        messaging.push_back(all[5 * r + 1]);
        overhead_s += all[5 * r + 1];
        oracle_s += all[5 * r + 2];
        oracle_patterns += all[5 * r + 3];
        idle_s += all[5 * r + 4];
      }
    }
    // Per pattern, as a share of the oracle's CPU per pattern on the workers (the ≤ 2 %
    // goal): the farm's CPU as a whole, and its part that the evaluations cause (rank 0's
    // message handling, the workers' messaging but for their idle waiting, which scales
    // with the time they have nothing to do: start-up, the end, the warm-up run).
    if (oracle_patterns > 0 && f) {
      const double per_pattern_us = 1e6 * oracle_s / oracle_patterns;
      const double per_eval_s = overhead_s - idle_s;
      report["oracle_cpu_per_pattern_us"] = per_pattern_us;
      report["worker_idle_wait_cpu_s"] = idle_s;
      report["farm_overhead_percent_of_oracle"] =
          100.0 * (1e6 * overhead_s / static_cast<double>(n)) / per_pattern_us;
      report["farm_overhead_without_idle_wait_percent_of_oracle"] =
          100.0 * (1e6 * per_eval_s / static_cast<double>(n)) / per_pattern_us;
    }
    report["cpu_s_per_rank"] = cpus;
    report["worker_messaging_cpu_s"] = messaging;
    // The farm's CPU per evaluation: rank 0's farm thread and the workers' time outside
    // the oracle, over the patterns.
    report["farm_cpu_per_pattern_us"] = 1e6 * overhead_s / static_cast<double>(n);
    std::printf("%s\n", report.dump().c_str());
  }
  return 0;
}
