// The batch oracle (sim/batch_oracle.hpp) against single runs and the reference:
//  - every field of every result equal to simulate()'s, bit for bit (but wall_time_s), on
//    random tasks of the default domain (each its own payload, so its own plant), in
//    batches larger than the 8 lanes (lanes refilled), on 1 and 2 threads, with every
//    instruction set the processor has;
//  - the same for N = 1, 3, 5, a saturating actuator (regime switches), pd (Kvc = 0 in
//    effect), a destabilising Kvc (a lane that diverges early), a start off rest, a step
//    budget that runs out (solver failure), a horizon that differs per lane, runs of very
//    different lengths (0.05 to 10 s, budgets, a clock read at every step), and a mixed
//    batch (modes, a law and a configuration the lanes do not take, run alone);
//  - ≥ 100 random tasks (seed 5, not used to choose anything) within 1e-6 of CVODE at
//    rtol 1e-13 with the kink located (tests/sim/oracle_reference.hpp);
//  - misuse refused before any run.
#include <flextune/control/law.hpp>
#include <flextune/plant/arm.hpp>
#include <flextune/sim/batch_oracle.hpp>
#include <flextune/sim/simulator.hpp>
#include <flextune/tune/objective.hpp>

#include "check.hpp"
#include "sim/oracle_reference.hpp"

#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

using namespace flextune;
constexpr double kDeg = 3.14159265358979323846 / 180.0;

namespace {

// What one batch needs to stay alive: the models and laws its tasks borrow.
struct Batch {
  std::vector<std::unique_ptr<plant::ArmModel>> models;
  std::vector<std::unique_ptr<control::ControlLaw>> laws;
  std::vector<sim::SimulationTask> tasks;

  sim::SimulationTask& add(const plant::ArmParams& p, std::unique_ptr<control::ControlLaw> law,
                           const sim::SimulationOptions& o) {
    models.push_back(std::make_unique<plant::ArmModel>(plant::build_arm(p)));
    laws.push_back(std::move(law));
    tasks.push_back({models.back().get(), laws.back().get(), o});
    return tasks.back();
  }
  void add_random(unsigned seed, int count, int modes, const sim::SimulationOptions& base) {
    for (const auto& t : flextune_test::random_tasks(seed, count)) {
      plant::ArmParams p;
      p.modes = modes;
      p.payload_mass_kg = t.payload_kg;
      sim::SimulationOptions o = base;
      o.theta_ref_rad = t.theta_ref_deg * kDeg;
      add(p, std::make_unique<control::MpidLaw>(control::Gains{t.kp, t.kd, t.kvc}), o);
    }
  }
};

sim::SimulationOptions criterion_only() {
  sim::SimulationOptions o;
  o.secondary_criteria = false;
  return o;
}

bool same(double a, double b) {
  return a == b || (std::isnan(a) && std::isnan(b));
}

// Every result equal to its single run, field by field; returns how many differ.
int compare_with_single(const Batch& b, unsigned threads, const char* what,
                        sim::BatchIsa isa = sim::BatchIsa::best) {
  const std::vector<sim::SimulationResult> batch =
      sim::simulate_batch(b.tasks, sim::BatchOptions{threads, isa});
  CHECK(batch.size() == b.tasks.size());
  int differ = 0, unstable = 0;
  for (std::size_t i = 0; i < b.tasks.size(); ++i) {
    const sim::SimulationTask& t = b.tasks[i];
    const sim::SimulationResult one = sim::simulate(*t.model, *t.law, t.options);
    const sim::SimulationResult& r = batch[i];
    const sim::Criteria &c = r.criteria, &d = one.criteria;
    const bool equal =
        r.stable == one.stable && r.settled == one.settled && r.reason == one.reason &&
        same(r.t_end_s, one.t_end_s) && r.rhs_evaluations == one.rhs_evaluations &&
        r.steps == one.steps && same(c.criterion, d.criterion) &&
        same(c.final_error_rad, d.final_error_rad) &&
        same(c.integral_delta_sq, d.integral_delta_sq) && same(c.ise_error, d.ise_error) &&
        same(c.settling_time_s, d.settling_time_s) && r.trajectory.size() == one.trajectory.size();
    unstable += one.stable ? 0 : 1;
    if (!equal) {
      ++differ;
      std::fprintf(stderr,
                   "%s, task %zu: batch C %.17g (%s, %ld RHS, %ld steps) vs single C %.17g (%s, "
                   "%ld RHS, %ld steps)\n",
                   what, i, c.criterion, r.reason.c_str(), r.rhs_evaluations, r.steps, d.criterion,
                   one.reason.c_str(), one.rhs_evaluations, one.steps);
    }
    CHECK(equal);
  }
  std::printf("%s: %zu runs (%d unstable) on %u thread(s), %s, %d differ from single runs\n", what,
              b.tasks.size(), unstable, threads, sim::batch_isa_name(isa), differ);
  return differ;
}

void check_accuracy(unsigned seed, int count) {
  Batch b;
  b.add_random(seed, count, 2, criterion_only());
  const auto results = sim::simulate_batch(b.tasks);
  int compared = 0;
  double worst = 0;
  for (std::size_t i = 0; i < b.tasks.size(); ++i) {
    const sim::SimulationTask& t = b.tasks[i];
    const auto* law = dynamic_cast<const control::MpidLaw*>(t.law);
    const auto ref =
        flextune_test::reference_criterion(*t.model, law->gains(), t.options.theta_ref_rad);
    CHECK(results[i].stable == ref.stable);
    if (!results[i].stable || !ref.stable) continue;
    ++compared;
    worst = std::max(worst, std::fabs(results[i].criteria.criterion / ref.criterion - 1));
    CHECK_NEAR(results[i].criteria.criterion, ref.criterion, 1e-6, 0);
  }
  std::printf("seed %u: %d of %d stable and compared with the reference, worst %.3e\n", seed,
              compared, count, worst);
  CHECK(compared >= 100);
}

}  // namespace

int main() {
  {
    Batch b;  // 37 runs: the lanes are refilled 4 times, the last pack is partly idle
    b.add_random(2, 37, 2, criterion_only());
    CHECK(compare_with_single(b, 1, "random, N = 2") == 0);
    CHECK(compare_with_single(b, 2, "random, N = 2") == 0);
    // Every instruction set this processor has gives the same bits (each is its own
    // compilation of the arithmetic, sim/batch_kernel.hpp).
    for (sim::BatchIsa isa :
         {sim::BatchIsa::baseline, sim::BatchIsa::avx2, sim::BatchIsa::avx512}) {
      if (sim::batch_isa_supported(isa)) {
        CHECK(compare_with_single(b, 1, "random, N = 2", isa) == 0);
      } else {
        std::printf("%s: not on this processor\n", sim::batch_isa_name(isa));
      }
    }
  }
  for (int modes : {1, 3, 5}) {
    Batch b;
    b.add_random(3, 10, modes, criterion_only());
    const std::string what = "random, N = " + std::to_string(modes);
    CHECK(compare_with_single(b, 1, what.c_str()) == 0);
  }
  {
    // Saturation at 10 V (600·0.42 V at the start: saturated, then linear, crossing both
    // regime boundaries), with and without Kvc; pd; a destabilising Kvc (diverges at
    // 9.7 s); a start off rest; a run out of steps; another horizon.
    Batch b;
    const plant::ArmParams p;
    sim::SimulationOptions sat = criterion_only();
    sat.max_abs_command_V = 10.0;
    for (double kvc : {0.0, 2e5, 8e5})
      b.add(p, std::make_unique<control::MpidLaw>(control::Gains{600, 400, kvc}), sat);
    sat.max_abs_command_V = 60.0;
    b.add(p, std::make_unique<control::MpidLaw>(control::Gains{700, 150, 5e5}), sat);
    b.add(p, control::make_law("pd", {600, 400, 0}), criterion_only());
    b.add(p, std::make_unique<control::MpidLaw>(control::Gains{600, 400, 5e7}), criterion_only());
    b.add(p, std::make_unique<control::MpidLaw>(control::Gains{600, 400, 3e6}), criterion_only());
    sim::SimulationOptions off_rest = criterion_only();
    off_rest.initial_positions = {0.1, 0.002, -0.001};
    off_rest.initial_rates = {0.0, 0.05, 0.0};
    b.add(p, std::make_unique<control::MpidLaw>(control::Gains{600, 400, 2e5}), off_rest);
    sim::SimulationOptions budget = criterion_only();
    budget.integrator.max_steps = 50;
    b.add(p, std::make_unique<control::MpidLaw>(control::Gains{600, 400, 2e5}), budget);
    sim::SimulationOptions short_run = criterion_only();
    short_run.t_final_s = 3.7;
    b.add(p, std::make_unique<control::MpidLaw>(control::Gains{600, 400, 2e5}), short_run);
    CHECK(compare_with_single(b, 1, "special cases") == 0);
    const auto r = sim::simulate_batch(b.tasks);
    CHECK(!r[5].stable && r[5].reason.find("exceeded its bound") != std::string::npos);
    CHECK(!r[8].stable && r[8].reason.find("max_steps") != std::string::npos);
    CHECK(r[9].stable && r[9].t_end_s == 3.7);
  }
  {
    // Runs of very different lengths, many more than the lanes (each lane refilled at a
    // different iteration): horizons from 0.05 to 10 s, step budgets that run out after
    // 20 and 300 steps, a wall-clock limit that never passes (the lanes whose clock is read
    // at every step). The lanes' loop head (the step cap, the last step ending at t_final,
    // the end of a run, its budget: advance() in sim/batch_kernel.hpp for the common path)
    // must give each run its single run's steps and evaluations exactly.
    Batch b;
    const plant::ArmParams p;
    const double horizons[] = {0.05, 10, 0.3, 1, 10, 3.7, 0.11, 6};
    for (int i = 0; i < 29; ++i) {
      sim::SimulationOptions o = criterion_only();
      o.t_final_s = horizons[i % 8];
      if (i % 7 == 3) o.integrator.max_steps = i % 2 ? 20 : 300;
      if (i % 5 == 2) o.wall_time_limit_s = 3600;
      o.theta_ref_rad = (10 + i) * kDeg;
      b.add(p, std::make_unique<control::MpidLaw>(control::Gains{600, 400, 3.5e4 * i}), o);
    }
    CHECK(compare_with_single(b, 1, "lengths from 0.05 to 10 s") == 0);
    CHECK(compare_with_single(b, 2, "lengths from 0.05 to 10 s") == 0);
  }
  {
    // Mixed: two numbers of modes, a law the lanes do not take (SUNDIALS), a run with the
    // metrics, one with all criteria, another integrator, and a group of one.
    Batch b;
    b.add_random(4, 9, 2, criterion_only());
    b.add_random(5, 3, 3, criterion_only());
    b.add_random(6, 1, 4, criterion_only());
    const plant::ArmParams p;
    b.add(p, control::make_law("mpid-relay", {600, 400, 2e5}), criterion_only());
    sim::SimulationOptions metrics = criterion_only();
    metrics.time_domain_metrics = true;
    b.add(p, std::make_unique<control::MpidLaw>(control::Gains{600, 400, 2e5}), metrics);
    b.add(p, std::make_unique<control::MpidLaw>(control::Gains{600, 400, 2e5}),
          sim::SimulationOptions{});
    sim::SimulationOptions arkode = criterion_only();
    arkode.integrator = sim::IntegratorSettings::defaults_for(ode::Method::arkode_erk);
    b.add(p, std::make_unique<control::MpidLaw>(control::Gains{600, 400, 2e5}), arkode);
    CHECK(!sim::batchable(b.tasks[13]) && !sim::batchable(b.tasks[14]) &&
          !sim::batchable(b.tasks[15]) && !sim::batchable(b.tasks[16]));
    CHECK(sim::batchable(b.tasks[0]));
    CHECK(compare_with_single(b, 2, "mixed") == 0);
  }
  {
    // The oracle objective's evaluate_all (the sweep's grid) gives evaluate()'s answers,
    // counted as as many evaluations; a point of the wrong size is refused.
    tune::Task task;
    task.gains = {600, 400, 0};
    const tune::OracleObjective oracle(plant::ArmParams{}, task, {"kvc"});
    std::vector<std::vector<double>> grid;
    for (int i = 0; i < 12; ++i) grid.push_back({5e6 * i / 11});  // the last ones diverge
    const auto all = oracle.evaluate_all(grid);
    CHECK(oracle.evaluations() == 12);
    int unstable = 0;
    for (std::size_t i = 0; i < grid.size(); ++i) {
      const tune::Evaluation one = oracle.evaluate(grid[i].data());
      CHECK(all[i].objective == one.objective);
      CHECK(all[i].feasible == one.feasible && all[i].reason == one.reason);
      unstable += one.stable() ? 0 : 1;
    }
    std::printf("evaluate_all: 12 Kvc, %d unstable, equal to evaluate()\n", unstable);
    CHECK(unstable > 0);
    CHECK_THROWS_WITH(oracle.evaluate_all({{1.0, 2.0}}), "a point has 2 gains");
  }
  check_accuracy(5, 110);
  {
    // Misuse: refused before any run, naming the option, as simulate() refuses it.
    Batch b;
    b.add_random(2, 3, 2, criterion_only());
    b.tasks[2].options.t_final_s = -1;
    CHECK_THROWS_WITH(sim::simulate_batch(b.tasks), "t_final_s");
    b.tasks[2].options.t_final_s = 10;
    b.tasks[1].law = nullptr;
    CHECK_THROWS_WITH(sim::simulate_batch(b.tasks), "task 1 has no model or no law");
    CHECK(sim::simulate_batch({}).empty());
  }
  return flextune_test::report();
}
