// Accuracy and cost of the oracle's integrators on random tasks of the default domain,
// against the ARKODE reference with the kink located (tests/sim/oracle_reference.hpp):
//   ./build/benchmarks/oracle_accuracy [seed] [tasks] [modes] [method] [rtol] [atol]
// prints per task the relative criterion error, and the worst and median over the tasks
// with the mean thread-CPU time per run. Used to choose dop853's default tolerances on one
// seed (1) and to report them on another (the test's seed).
#include <flextune/control/law.hpp>
#include <flextune/plant/arm.hpp>
#include <flextune/sim/simulator.hpp>

#include "sim/oracle_reference.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>

using namespace flextune;

namespace {
double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}
}  // namespace

int main(int argc, char** argv) {
  const unsigned seed = argc > 1 ? static_cast<unsigned>(std::atoi(argv[1])) : 1;
  const int count = argc > 2 ? std::atoi(argv[2]) : 60;
  const int modes = argc > 3 ? std::atoi(argv[3]) : 2;
  const ode::Method method = ode::parse_method(argc > 4 ? argv[4] : "dop853");
  sim::IntegratorSettings settings = sim::IntegratorSettings::defaults_for(method);
  if (argc > 5) settings.relative_tolerance = std::atof(argv[5]);
  if (argc > 6) settings.absolute_tolerance = std::atof(argv[6]);
  // FLEXTUNE_REFERENCE_RTOL: the reference's tolerance (default 1e-13), to check it.
  const char* ref_rtol_text = std::getenv("FLEXTUNE_REFERENCE_RTOL");
  const double ref_rtol = ref_rtol_text != nullptr ? std::atof(ref_rtol_text) : 1e-13;
  std::vector<double> errors;
  double cpu = 0;
  long rhs = 0;
  int runs = 0;
  for (const auto& task : flextune_test::random_tasks(seed, count)) {
    plant::ArmParams p;
    p.modes = modes;
    p.payload_mass_kg = task.payload_kg;
    const plant::ArmModel model = plant::build_arm(p);
    const control::Gains g{task.kp, task.kd, task.kvc};
    const double theta_ref = task.theta_ref_deg * 3.14159265358979323846 / 180.0;
    const auto ref = flextune_test::reference_criterion(model, g, theta_ref, ref_rtol);
    sim::SimulationOptions o;
    o.theta_ref_rad = theta_ref;
    o.secondary_criteria = false;
    o.integrator = settings;
    const control::MpidLaw law(g);
    const double c0 = thread_cpu_s();
    const sim::SimulationResult r = sim::simulate(model, law, o);
    cpu += thread_cpu_s() - c0;
    rhs += r.rhs_evaluations;
    ++runs;
    if (r.stable != ref.stable) {
      std::printf("task %.3f %.3f %.1f %.1f %.4g: stable %d, reference %d\n", task.theta_ref_deg,
                  task.payload_kg, task.kp, task.kd, task.kvc, r.stable, ref.stable);
      errors.push_back(1.0);
      continue;
    }
    if (!r.stable) continue;
    const double err = std::fabs(r.criteria.criterion / ref.criterion - 1);
    errors.push_back(err);
    std::printf("task %6.3f %5.3f %6.1f %6.1f %9.4g: C %.10e ref %.10e err %.2e rhs %ld\n",
                task.theta_ref_deg, task.payload_kg, task.kp, task.kd, task.kvc,
                r.criteria.criterion, ref.criterion, err, r.rhs_evaluations);
  }
  std::sort(errors.begin(), errors.end());
  std::printf(
      "seed %u, %d tasks (%zu compared), N = %d, %s rtol %g atol %g: worst %.2e, median "
      "%.2e, mean CPU %.3f ms, mean RHS %ld\n",
      seed, count, errors.size(), modes, ode::method_name(method).c_str(),
      settings.relative_tolerance, settings.absolute_tolerance, errors.back(),
      errors[errors.size() / 2], 1e3 * cpu / runs, rhs / runs);
  return 0;
}
