// The default surrogate's data set (400 LHS patterns, seed 1, the default domain, mpid,
// criterion only: tune::DefaultSurrogateOptions) generated in memory three ways, each on
// `threads` threads (default 2), wall time and process CPU:
//   batch   data::generate as it is (evaluate_chunk: the batch oracle, sim/batch_oracle.hpp)
//   dop853  the same chunks, one sim::simulate() per pattern (the path before the batch)
//   arkode  one simulate() per pattern with ARKODE Cash–Karp at its defaults (the oracle
//           before issue 13)
// and checks that batch and dop853 give the same rows bit for bit (and arkode within 1e-6).
//   ./build/benchmarks/dataset_timing [threads] [repetitions]
#include <flextune/control/law.hpp>
#include <flextune/data/generate.hpp>
#include <flextune/sim/simulator.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>
#include <vector>

using namespace flextune;

namespace {

constexpr double kPi = 3.14159265358979323846;

data::ChunkEvaluator single_runs(ode::Method method) {
  return [method](const data::GenerateOptions& o, const std::vector<std::vector<double>>& points) {
    std::vector<data::PatternResult> rows;
    for (const auto& x : points) {
      plant::ArmParams params = o.plant;
      params.payload_mass_kg = x[1];
      const plant::ArmModel model = plant::build_arm(params);
      const auto law = control::make_law(o.law, control::Gains{x[2], x[3], x[4]});
      sim::SimulationOptions so;
      so.theta_ref_rad = x[0] * kPi / 180.0;  // as evaluate_chunk rounds it
      so.t_final_s = o.t_final_s;
      so.max_abs_command_V = o.max_abs_command_V;
      so.secondary_criteria = false;
      so.integrator = sim::IntegratorSettings::defaults_for(method);
      const sim::SimulationResult r = sim::simulate(model, *law, so);
      data::PatternResult row;
      row.stable = r.stable && std::isfinite(r.criteria.criterion);
      row.criterion = row.stable ? r.criteria.criterion : INFINITY;
      if (!row.stable) row.reason = r.stable ? "non-finite criterion" : r.reason;
      rows.push_back(row);
    }
    return rows;
  };
}

double process_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

struct Timing {
  double wall_s = 1e300, cpu_s = 1e300;
  data::Dataset rows;
};

Timing measure(const data::GenerateOptions& o, int repetitions) {
  Timing t;
  for (int k = 0; k < repetitions; ++k) {
    const auto w0 = std::chrono::steady_clock::now();
    const double c0 = process_cpu_s();
    t.rows = data::generate(o);
    t.cpu_s = std::min(t.cpu_s, process_cpu_s() - c0);
    t.wall_s = std::min(
        t.wall_s, std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count());
  }
  return t;
}

}  // namespace

int main(int argc, char** argv) {
  data::GenerateOptions o;  // the default surrogate's recipe (tune/default_surrogate.cpp)
  o.n = 400;
  o.design = data::DesignKind::lhs;
  o.seed = 1;
  o.threads = argc > 1 ? static_cast<unsigned>(std::atoi(argv[1])) : 2;
  const int repetitions = argc > 2 ? std::atoi(argv[2]) : 3;

  const Timing batch = measure(o, repetitions);
  o.evaluator = single_runs(ode::Method::dop853);
  const Timing single = measure(o, repetitions);
  o.evaluator = single_runs(ode::Method::arkode_erk);
  const Timing arkode = measure(o, std::max(1, repetitions / 3));

  std::size_t differ = 0, beyond = 0;
  for (std::size_t i = 0; i < batch.rows.size(); ++i) {
    const double a = batch.rows.criterion[i], b = single.rows.criterion[i],
                 c = arkode.rows.criterion[i];
    differ += !(a == b) && !(std::isnan(a) && std::isnan(b));
    beyond += std::isfinite(a) && std::isfinite(c) && std::fabs(a / c - 1) > 1e-6;
  }
  std::printf("400 patterns on %u thread(s), best of %d (wall, process CPU):\n", o.threads,
              repetitions);
  std::printf("  batch  %.3f s  %.3f s CPU\n", batch.wall_s, batch.cpu_s);
  std::printf("  dop853 %.3f s  %.3f s CPU  (%.1fx the batch's wall time)\n", single.wall_s,
              single.cpu_s, single.wall_s / batch.wall_s);
  std::printf("  arkode %.3f s  %.3f s CPU  (%.1fx the batch's wall time)\n", arkode.wall_s,
              arkode.cpu_s, arkode.wall_s / batch.wall_s);
  std::printf("rows differing batch/dop853: %zu; batch/arkode beyond 1e-6: %zu\n", differ, beyond);
  return differ == 0 ? 0 : 1;
}
