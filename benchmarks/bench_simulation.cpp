// Cost of one 10 s simulation of the default task (24°, 0.5 kg, Kp 600, Kd 400) with
// N = 1…5 modes: median time per run, RHS evaluations and steps as counters.
//   ./build/benchmarks/bench_simulation --benchmark_repetitions=5
//       --benchmark_report_aggregates_only=true   (one command line)
// "criterion_only" is the oracle's configuration (what dataset and tune run);
// "all_criteria" also integrates ∫δ², ∫tδ², ∫e², ∫t|e|; the integrator variants are
// the alternatives measured when choosing the default (simulator.cpp).
#include <flextune/control/law.hpp>
#include <flextune/plant/arm.hpp>
#include <flextune/sim/simulator.hpp>

#include <benchmark/benchmark.h>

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
  o.integrator.method = method;
  o.time_domain_metrics = metrics;
  sim::SimulationResult r;
  for (auto _ : state) {
    r = sim::simulate(model, law, o);
    benchmark::DoNotOptimize(r.criteria.criterion);
  }
  state.counters["rhs_evaluations"] = static_cast<double>(r.rhs_evaluations);
  state.counters["steps"] = static_cast<double>(r.steps);
}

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

BENCHMARK(BM_CriterionOnly_Kvc2e5)->DenseRange(1, 5)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CriterionOnly_Kvc0)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CriterionOnly_Kvc8e5)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CriterionAndMetrics_Kvc2e5)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_AllCriteria_Kvc2e5)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CvodeAdams_Kvc2e5)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CvodeBdf_Kvc2e5)->Arg(2)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
