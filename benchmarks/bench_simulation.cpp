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
#include <flextune/sim/simulator.hpp>

#include "sim/oracle_reference.hpp"

#include <benchmark/benchmark.h>

#include <cmath>

using namespace flextune;

namespace {

void run(benchmark::State& state, ode::Method method, bool all_criteria, double kvc,
         bool metrics = false) {
  plant::ArmParams p;
  p.modes = static_cast<int>(state.range(0));
  const plant::ArmModel model = plant::build_arm(p);
  const control::MpidLaw law({600, 400, kvc});
  sim::SimulationOptions o;
  o.secondary_criteria = all_criteria;
  o.integrator = sim::IntegratorSettings::defaults_for(method);
  o.time_domain_metrics = metrics;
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
BENCHMARK(BM_CriterionOnly_Kvc2e5)->DenseRange(1, 5)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CriterionOnly_Kvc0)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CriterionOnly_Kvc8e5)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CriterionAndMetrics_Kvc2e5)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_AllCriteria_Kvc2e5)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CvodeAdams_Kvc2e5)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CvodeBdf_Kvc2e5)->Arg(2)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
