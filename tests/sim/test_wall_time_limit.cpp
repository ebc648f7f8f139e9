// The per-run wall-clock limit (SimulationOptions::wall_time_limit_s) on every integrator
// path: dop853 criterion only, dop853 observed (the §9 metrics), SUNDIALS (a law dop853
// does not take, and a SUNDIALS method asked for), and the batch oracle's lanes. A limit
// of 1 ns has passed at the first check (after sim::Deadline::kCheckEvery steps, which
// every one of these runs takes), so the outcome is certain whatever the machine's speed:
// the test asserts the state and the reason, never a duration.
#include <flextune/control/law.hpp>
#include <flextune/plant/arm.hpp>
#include <flextune/sim/batch_oracle.hpp>
#include <flextune/sim/deadline.hpp>
#include <flextune/sim/simulator.hpp>

#include "check.hpp"

#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

using namespace flextune;

namespace {

bool starts_with(const std::string& s, const std::string& prefix) {
  return s.rfind(prefix, 0) == 0;
}

// A failure, not a divergence: no verdict and no criterion, the reason naming the limit,
// the simulated time reached (before the horizon) and the horizon.
void check_failed(const sim::SimulationResult& r, const char* what) {
  std::printf("%s: %s\n", what, r.reason.c_str());
  CHECK(r.failed);
  CHECK(!r.stable && !r.settled);
  CHECK(std::isnan(r.criteria.criterion));
  CHECK(starts_with(r.reason, "wall-clock limit 1e-09 s exceeded at t = "));
  CHECK(r.reason.size() > 8 && r.reason.substr(r.reason.size() - 8) == " of 10 s");
  CHECK(r.t_end_s > 0 && r.t_end_s < 10);
}

}  // namespace

int main() {
  const plant::ArmModel model = plant::build_arm({});
  const control::MpidLaw mpid(control::Gains{600, 400, 2e5});
  sim::SimulationOptions o;
  o.secondary_criteria = false;

  // No limit (the default): the run completes, as before.
  const sim::SimulationResult free_run = sim::simulate(model, mpid, o);
  CHECK(!free_run.failed && free_run.stable && free_run.reason == "completed");
  // A generous limit changes nothing: bit for bit the unlimited run.
  sim::SimulationOptions generous = o;
  generous.wall_time_limit_s = 3600;
  const sim::SimulationResult generous_run = sim::simulate(model, mpid, generous);
  CHECK(!generous_run.failed && generous_run.criteria.criterion == free_run.criteria.criterion);
  CHECK(generous_run.steps == free_run.steps);

  sim::SimulationOptions tight = o;
  tight.wall_time_limit_s = 1e-9;
  check_failed(sim::simulate(model, mpid, tight), "dop853");

  sim::SimulationOptions observed = tight;
  observed.time_domain_metrics = true;
  observed.secondary_criteria = true;
  check_failed(sim::simulate(model, mpid, observed), "dop853 observed");

  sim::SimulationOptions arkode = tight;
  arkode.integrator = sim::IntegratorSettings::defaults_for(ode::Method::arkode_erk);
  check_failed(sim::simulate(model, mpid, arkode), "arkode-erk");
  sim::SimulationOptions cvode = tight;
  cvode.integrator = sim::IntegratorSettings::defaults_for(ode::Method::cvode_bdf);
  check_failed(sim::simulate(model, mpid, cvode), "cvode-bdf");
  const auto relay = control::make_law("mpid-relay", control::Gains{600, 400, 2e5});
  check_failed(sim::simulate(model, *relay, tight), "mpid-relay on SUNDIALS");

  // The batch: the limited lanes fail, the others are their single runs bit for bit (a
  // lane's limit is its own).
  std::vector<sim::SimulationTask> tasks;
  for (int i = 0; i < 19; ++i) tasks.push_back({&model, &mpid, i % 3 == 0 ? tight : o});
  const std::vector<sim::SimulationResult> batch = sim::simulate_batch(tasks);
  for (std::size_t i = 0; i < batch.size(); ++i) {
    if (i % 3 == 0) {
      check_failed(batch[i], "batch lane");
    } else {
      CHECK(!batch[i].failed && batch[i].criteria.criterion == free_run.criteria.criterion);
      CHECK(batch[i].steps == free_run.steps);
    }
  }

  // The deadline itself: infinite never passes; a passed one stays passed.
  sim::Deadline none;
  for (unsigned k = 0; k < 3 * sim::Deadline::kCheckEvery; ++k) CHECK(!none.passed());
  sim::Deadline past(1e-9);
  bool seen = false;
  for (unsigned k = 0; k < sim::Deadline::kCheckEvery && !seen; ++k) seen = past.passed();
  CHECK(seen && past.passed() && past.has_passed());

  // Misuse: a limit that is not > 0.
  for (double bad : {0.0, -1.0, std::numeric_limits<double>::quiet_NaN()}) {
    sim::SimulationOptions b = o;
    b.wall_time_limit_s = bad;
    CHECK_THROWS_WITH(sim::simulate(model, mpid, b), "wall_time_limit_s");
  }
  return flextune_test::report();
}
