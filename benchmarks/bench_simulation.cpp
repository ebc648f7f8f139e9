// Cost of one 10 s simulation of the default task (24°, 0.5 kg, Kp 600, Kd 400) with
// N = 1…5 modes: median time per run, RHS evaluations and steps as counters.
//   ./build/benchmarks/bench_simulation --benchmark_repetitions=5
//       --benchmark_report_aggregates_only=true   (one command line)
// "criterion_only" is the oracle's configuration (what dataset and tune run);
// "all_criteria" also integrates ∫δ², ∫tδ², ∫e², ∫t|e|; "and_metrics" observes the §9
// grid as `simulate` does. Dop853 is the default (sim/fast_oracle.hpp); the SUNDIALS
// variants run at their own defaults (IntegratorSettings::defaults_for). Counters: RHS
// evaluations, steps, and rel_error, the criterion's relative error against CVODE at rtol
// 1e-13 with the kink located (tests/sim/oracle_reference.hpp), computed once outside the
// timed loop. CPU is the benchmark thread's CPU time (robust to load on a shared machine).
#include <flextune/control/law.hpp>
#include <flextune/plant/arm.hpp>
#include <flextune/sim/batch_oracle.hpp>
#include <flextune/sim/simulator.hpp>

#include "sim/oracle_reference.hpp"

#include <benchmark/benchmark.h>

#include <cmath>
#include <memory>
#include <vector>

using namespace flextune;

namespace {

void run(benchmark::State& state, ode::Method method, bool all_criteria, double kvc,
         bool metrics = false, double wall_time_limit_s = INFINITY) {
  plant::ArmParams p;
  p.modes = static_cast<int>(state.range(0));
  const plant::ArmModel model = plant::build_arm(p);
  const control::MpidLaw law({600, 400, kvc});
  sim::SimulationOptions o;
  o.secondary_criteria = all_criteria;
  o.integrator = sim::IntegratorSettings::defaults_for(method);
  o.time_domain_metrics = metrics;
  o.wall_time_limit_s = wall_time_limit_s;
  sim::SimulationResult r;
  for (auto _ : state) {
    r = sim::simulate(model, law, o);
    // The whole result: DoNotOptimize on the double member (Debian's Google Benchmark,
    // "+m,r" constraint) left garbage in it.
    benchmark::DoNotOptimize(r);
  }
  state.counters["rhs_evaluations"] = static_cast<double>(r.rhs_evaluations);
  state.counters["steps"] = static_cast<double>(r.steps);
  const auto ref = flextune_test::reference_criterion(model, {600, 400, kvc}, o.theta_ref_rad);
  state.counters["rel_error"] = std::fabs(r.criteria.criterion / ref.criterion - 1);
}

void BM_Dop853_CriterionOnly_Kvc2e5(benchmark::State& s) {
  run(s, ode::Method::dop853, false, 2e5);
}
void BM_Dop853_CriterionOnly_Kvc0(benchmark::State& s) {
  run(s, ode::Method::dop853, false, 0);
}
void BM_Dop853_CriterionOnly_Kvc8e5(benchmark::State& s) {
  run(s, ode::Method::dop853, false, 8e5);
}
void BM_Dop853_CriterionAndMetrics_Kvc2e5(benchmark::State& s) {
  run(s, ode::Method::dop853, false, 2e5, true);
}
void BM_Dop853_AllCriteria_Kvc2e5(benchmark::State& s) {
  run(s, ode::Method::dop853, true, 2e5);
}
// With a wall-clock limit that never passes (an hour): what checking the deadline costs
// (sim/deadline.hpp), against BM_Dop853_CriterionOnly_Kvc2e5; the same for CVODE BDF and
// the batch below (BM_Batch_Limited against BM_Batch).
void BM_Dop853_CriterionOnly_Kvc2e5_Limited(benchmark::State& s) {
  run(s, ode::Method::dop853, false, 2e5, false, 3600);
}
void BM_CvodeBdf_Kvc2e5_Limited(benchmark::State& s) {
  run(s, ode::Method::cvode_bdf, false, 2e5, false, 3600);
}

// The batch oracle (sim/batch_oracle.hpp): range(1) runs of the default task at Kvc evenly
// over [0, 1e6] (a sweep's grid: each lane its own crossings and step sizes), N =
// range(0). "per_run" is CPU per run (the benchmark thread's; with threads, the process's
// CPU over all of them); compare it with BM_Dop853_CriterionOnly_Kvc2e5 and with
// BM_Dop853_Sweep (the same grid run one by one).
std::vector<sim::SimulationTask> sweep_tasks(const plant::ArmModel& model, int count,
                                             std::vector<std::unique_ptr<control::MpidLaw>>& laws,
                                             double wall_time_limit_s = INFINITY) {
  sim::SimulationOptions o;
  o.secondary_criteria = false;
  o.wall_time_limit_s = wall_time_limit_s;
  std::vector<sim::SimulationTask> tasks;
  for (int i = 0; i < count; ++i) {
    laws.push_back(std::make_unique<control::MpidLaw>(
        control::Gains{600, 400, count > 1 ? 1e6 * i / (count - 1) : 2e5}));
    tasks.push_back({&model, laws.back().get(), o});
  }
  return tasks;
}

void batch(benchmark::State& state, unsigned threads, sim::BatchIsa isa = sim::BatchIsa::best,
           double wall_time_limit_s = INFINITY) {
  plant::ArmParams p;
  p.modes = static_cast<int>(state.range(0));
  const plant::ArmModel model = plant::build_arm(p);
  std::vector<std::unique_ptr<control::MpidLaw>> laws;
  const auto tasks = sweep_tasks(model, static_cast<int>(state.range(1)), laws, wall_time_limit_s);
  std::vector<sim::SimulationResult> r;
  for (auto _ : state) {
    r = sim::simulate_batch(tasks, sim::BatchOptions{threads, isa});
    benchmark::DoNotOptimize(r);
  }
  long rhs = 0;
  for (const auto& x : r) rhs += x.rhs_evaluations;
  state.counters["per_run"] = benchmark::Counter(
      static_cast<double>(tasks.size()),
      benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.counters["rhs_per_run"] = static_cast<double>(rhs) / static_cast<double>(tasks.size());
}
void BM_Batch(benchmark::State& s) {
  batch(s, 1);
}
void BM_Batch_Limited(benchmark::State& s) {
  batch(s, 1, sim::BatchIsa::best, 3600);
}
void BM_Batch_2Threads(benchmark::State& s) {
  batch(s, 2);
}
// The instruction sets the build carries (sim::BatchIsa), on this processor.
void BM_Batch_Baseline(benchmark::State& s) {
  batch(s, 1, sim::BatchIsa::baseline);
}
void BM_Batch_Avx2(benchmark::State& s) {
  batch(s, 1, sim::BatchIsa::avx2);
}

// The same grid, one simulate() after another.
void BM_Dop853_Sweep(benchmark::State& state) {
  plant::ArmParams p;
  p.modes = static_cast<int>(state.range(0));
  const plant::ArmModel model = plant::build_arm(p);
  std::vector<std::unique_ptr<control::MpidLaw>> laws;
  const auto tasks = sweep_tasks(model, static_cast<int>(state.range(1)), laws);
  for (auto _ : state) {
    for (const auto& t : tasks) {
      sim::SimulationResult r = sim::simulate(*t.model, *t.law, t.options);
      benchmark::DoNotOptimize(r);
    }
  }
  state.counters["per_run"] = benchmark::Counter(
      static_cast<double>(tasks.size()),
      benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

// ARKODE Cash–Karp at 1e-8 (the default before dop853).
void BM_CriterionOnly_Kvc2e5(benchmark::State& s) {
  run(s, ode::Method::arkode_erk, false, 2e5);
}
void BM_CriterionOnly_Kvc0(benchmark::State& s) {
  run(s, ode::Method::arkode_erk, false, 0);
}
void BM_CriterionOnly_Kvc8e5(benchmark::State& s) {
  run(s, ode::Method::arkode_erk, false, 8e5);
}
// The DESIGN §9 metrics on the 1 ms grid (what `simulate` prints); the oracle needs only
// `settled`, which the final state decides at no cost.
void BM_CriterionAndMetrics_Kvc2e5(benchmark::State& s) {
  run(s, ode::Method::arkode_erk, false, 2e5, true);
}
void BM_AllCriteria_Kvc2e5(benchmark::State& s) {
  run(s, ode::Method::arkode_erk, true, 2e5);
}
void BM_CvodeAdams_Kvc2e5(benchmark::State& s) {
  run(s, ode::Method::cvode_adams, false, 2e5);
}
void BM_CvodeBdf_Kvc2e5(benchmark::State& s) {
  run(s, ode::Method::cvode_bdf, false, 2e5);
}

}  // namespace

BENCHMARK(BM_Dop853_CriterionOnly_Kvc2e5)->DenseRange(1, 5)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Dop853_CriterionOnly_Kvc0)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Dop853_CriterionOnly_Kvc8e5)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Dop853_CriterionAndMetrics_Kvc2e5)->DenseRange(1, 5)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Dop853_AllCriteria_Kvc2e5)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Batch)
    ->ArgsProduct({{1, 2, 3, 4, 5}, {40}})
    ->Args({2, 8})
    ->Args({2, 16})
    ->Args({2, 400})
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Dop853_CriterionOnly_Kvc2e5_Limited)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Batch_Limited)->Args({2, 40})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CvodeBdf_Kvc2e5_Limited)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Batch_Baseline)->Args({2, 40})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Batch_Avx2)->Args({2, 40})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Batch_2Threads)
    ->Args({2, 40})
    ->Args({2, 400})
    ->MeasureProcessCPUTime()
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Dop853_Sweep)->ArgsProduct({{1, 2, 3, 4, 5}, {40}})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CriterionOnly_Kvc2e5)->DenseRange(1, 5)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CriterionOnly_Kvc0)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CriterionOnly_Kvc8e5)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CriterionAndMetrics_Kvc2e5)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_AllCriteria_Kvc2e5)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CvodeAdams_Kvc2e5)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CvodeBdf_Kvc2e5)->Arg(2)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
