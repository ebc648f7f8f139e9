// The run farm hook (tune/run_farm.hpp): with a farm installed, every oracle run of an
// OracleObjective — single, batched, all-metrics — and so of tune(), the learning loop and
// robust tuning, goes to the farm, and the results are the ones this process computes,
// bit for bit. The farm here evaluates with run_locally() and records what it was sent.
#include <flextune/archive/archive.hpp>
#include <flextune/data/generate.hpp>
#include <flextune/tune/archived_objective.hpp>
#include <flextune/tune/robust.hpp>
#include <flextune/tune/run_farm.hpp>
#include <flextune/tune/tune.hpp>

#include "../check.hpp"
#include "robust_problem.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

using namespace flextune;

namespace {

class RecordingFarm final : public tune::RunFarm {
 public:
  explicit RecordingFarm(std::size_t capacity) : capacity_(capacity) {}
  std::vector<sim::SimulationResult> run(const std::vector<archive::RunKey>& keys) override {
    runs_ += static_cast<long>(keys.size());
    ++calls_;
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      for (const auto& k : keys) limits_.push_back(k.options.wall_time_limit_s);
    }
    return tune::run_locally(keys, 1);
  }
  std::size_t capacity() const override { return capacity_; }
  long runs() const { return runs_.load(); }
  long calls() const { return calls_.load(); }
  std::vector<double> limits() const {
    const std::lock_guard<std::mutex> lock(mutex_);
    return limits_;
  }

 private:
  std::size_t capacity_;
  std::atomic<long> runs_{0}, calls_{0};
  mutable std::mutex mutex_;
  std::vector<double> limits_;
};

bool same_bits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

bool same_evaluation(const tune::Evaluation& a, const tune::Evaluation& b) {
  if (!same_bits(a.objective, b.objective) || a.feasible != b.feasible ||
      a.unsettled != b.unsettled || a.reason != b.reason ||
      a.requirement_values.size() != b.requirement_values.size()) {
    return false;
  }
  for (std::size_t i = 0; i < a.requirement_values.size(); ++i) {
    if (!same_bits(a.requirement_values[i], b.requirement_values[i])) return false;
  }
  return true;
}

bool same_criteria(const sim::SimulationResult& a, const sim::SimulationResult& b) {
  const sim::Criteria &x = a.criteria, &y = b.criteria;
  return a.stable == b.stable && a.settled == b.settled && a.reason == b.reason &&
         a.steps == b.steps && a.rhs_evaluations == b.rhs_evaluations &&
         same_bits(x.criterion, y.criterion) && same_bits(x.settling_time_s, y.settling_time_s) &&
         same_bits(x.overshoot_percent, y.overshoot_percent) &&
         same_bits(x.peak_abs_command_V, y.peak_abs_command_V) &&
         same_bits(x.rise_time_s, y.rise_time_s) &&
         same_bits(x.peak_tip_deflection_m, y.peak_tip_deflection_m);
}

tune::OracleObjective objective_with_requirement() {
  sim::SimulationOptions options;
  options.wall_time_limit_s = 30;  // travels with the key, though not part of it
  return tune::OracleObjective({}, {}, {"kvc"}, "mpid", options, {{sim::Metric::criterion, 1.0}},
                               {sim::Metric::overshoot_percent});
}

// Single, batched (stable and diverging points, one given twice) and all-metrics runs: the
// farm gets each, and the evaluations are the local ones bit for bit.
void test_objective_runs_go_to_the_farm() {
  const tune::OracleObjective local = objective_with_requirement();
  const std::vector<std::vector<double>> points = {{0}, {2e5}, {8e5}, {2e5}, {-4e6}};
  const std::vector<tune::Evaluation> want = local.evaluate_all(points);
  const double kvc = 3e5;
  const tune::Evaluation want_one = local.evaluate(&kvc);
  const sim::SimulationResult want_all = local.simulate_all_metrics(&kvc);
  CHECK(!want[4].stable());  // a diverging run is among them

  RecordingFarm farm(4);
  const tune::OracleObjective farmed = objective_with_requirement();
  {
    const tune::ScopedRunFarm use(&farm);
    CHECK(tune::run_farm() == &farm);
    const std::vector<tune::Evaluation> got = farmed.evaluate_all(points);
    CHECK(got.size() == want.size());
    for (std::size_t i = 0; i < got.size() && i < want.size(); ++i) {
      CHECK(same_evaluation(got[i], want[i]));
    }
    CHECK(farm.calls() == 1);  // one batch, one call
    CHECK(same_evaluation(farmed.evaluate(&kvc), want_one));
    CHECK(same_criteria(farmed.simulate_all_metrics(&kvc), want_all));
  }
  CHECK(tune::run_farm() == nullptr);  // the scope restored "this process"
  CHECK(farm.runs() == 7);
  CHECK(farmed.evaluations() == 7);
  for (double limit : farm.limits()) CHECK(limit == 30);
}

// run_locally builds each plant once and gives each key its own plant's run; a trajectory
// has no key.
void test_run_locally() {
  std::vector<archive::RunKey> keys;
  std::vector<sim::SimulationResult> want;
  for (double payload : {0.25, 0.5, 0.25}) {
    archive::RunKey k;
    k.arm.payload_mass_kg = payload;
    k.law = "mpid";
    k.gains.kvc_V_s_per_m2 = 1e5;
    keys.push_back(k);
    const auto law = control::make_law("mpid", k.gains);
    want.push_back(sim::simulate(plant::build_arm(k.arm), *law, k.options));
  }
  CHECK(!same_bits(want[0].criteria.criterion, want[1].criteria.criterion));
  const std::vector<sim::SimulationResult> got = tune::run_locally(keys, 2);
  CHECK(got.size() == 3);
  for (std::size_t i = 0; i < got.size() && i < 3; ++i) CHECK(same_criteria(got[i], want[i]));
  keys[1].options.sample_interval_s = 0.01;
  CHECK_THROWS_WITH(tune::run_locally(keys, 1), "records a trajectory has no key");
}

// Threads for single oracle calls: the cores, or the farm's capacity when larger.
void test_oracle_threads() {
  const unsigned cores = std::max(1U, std::thread::hardware_concurrency());
  CHECK(tune::oracle_threads() == cores);
  RecordingFarm big(cores + 61);
  {
    const tune::ScopedRunFarm use(&big);
    CHECK(tune::oracle_threads() == cores + 61);
  }
  RecordingFarm small(1);
  const tune::ScopedRunFarm use(&small);
  CHECK(tune::oracle_threads() == cores);
}

tune::TuneRequest learn_request() {
  tune::TuneRequest r;
  r.task.theta_ref_rad = 20 * M_PI / 180;
  r.task.payload_mass_kg = 0.4;
  r.arm.payload_mass_kg = 0.4;
  r.task.gains.kp_V_per_rad = 500;
  r.task.gains.kd_V_s_per_rad = 300;
  r.strategy = tune::Strategy::learn;
  r.learn_batch = 2;  // batches through evaluate_all
  return r;
}

// tune() with the learning loop and a robust tuning: every oracle run through the farm,
// the same answer as without it.
void test_strategies_through_the_farm() {
  const tune::TuneSummary want = tune::tune(learn_request());
  RecordingFarm farm(6);
  tune::TuneSummary got;
  {
    const tune::ScopedRunFarm use(&farm);
    got = tune::tune(learn_request());
  }
  CHECK(got.feasible == want.feasible);
  CHECK(got.gains.size() == 1 && want.gains.size() == 1);
  CHECK(same_bits(got.gains.at(0), want.gains.at(0)));
  CHECK(same_bits(got.objective_oracle, want.objective_oracle));
  CHECK(got.oracle_evaluations == want.oracle_evaluations);
  CHECK(farm.runs() == got.oracle_evaluations);

  tune::RobustRequest r = flextune_test::robust_problem(tune::Strategy::sweep);
  r.nominal.sweep_points = 7;
  r.uncertainty.samples = 4;
  r.curve_points = 5;
  const tune::RobustSummary robust_want = tune::tune_robust(r);
  RecordingFarm robust_farm(6);
  tune::RobustSummary robust_got;
  {
    const tune::ScopedRunFarm use(&robust_farm);
    robust_got = tune::tune_robust(r);
  }
  CHECK(same_bits(robust_got.tuned.gains.at(0), robust_want.tuned.gains.at(0)));
  CHECK(same_bits(robust_got.robust_objective_oracle, robust_want.robust_objective_oracle));
  CHECK(robust_got.verification.size() == robust_want.verification.size());
  // The sweep's 7 × 4 runs, the verification set, the nominal point and the curve: every one
  // the robust tuning counts went to the farm.
  CHECK(robust_got.report_oracle_evaluations == 5);  // the curve's points
  CHECK(robust_farm.runs() == robust_got.total_oracle_evaluations());
  CHECK(robust_farm.runs() > 7 * 4 + static_cast<long>(robust_got.verification.size()));
}

// A farm that fails on its second call, as a killed rank ends an MPI job mid-batch.
class FailingFarm final : public tune::RunFarm {
 public:
  std::vector<sim::SimulationResult> run(const std::vector<archive::RunKey>& keys) override {
    if (++calls_ > 1) throw std::runtime_error("rank 1 is gone");
    first_call_runs_ = static_cast<long>(keys.size());
    return tune::run_locally(keys, 1);
  }
  std::size_t capacity() const override { return 1; }
  long first_call_runs() const { return first_call_runs_; }

 private:
  int calls_ = 0;
  long first_call_runs_ = 0;
};

// A large batch through the archive goes to the oracle in pieces, each stored as it comes
// back: a batch cut short keeps every piece before the failure.
void test_archived_batch_kept_in_pieces() {
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() /
      ("flextune_test_run_farm_" + std::to_string(::getpid()) + ".ftarc");
  std::filesystem::remove(path);
  const unsigned cores = std::max(1U, std::thread::hardware_concurrency());
  const std::size_t n = 2 * 64 * std::max<std::size_t>(cores, 4) + 600;
  std::vector<std::vector<double>> points;
  for (std::size_t i = 0; i < n; ++i) points.push_back({1e6 * static_cast<double>(i) / n});
  const tune::OracleObjective oracle({}, {}, {"kvc"});
  FailingFarm farm;
  {
    archive::ArchiveOptions options;
    options.path = path;
    archive::Archive store(options);
    const tune::ArchivedObjective archived(oracle, store);
    const tune::ScopedRunFarm use(&farm);
    CHECK_THROWS_WITH(archived.evaluate_all(points), "rank 1 is gone");
  }
  archive::ArchiveOptions options;
  options.path = path;
  options.read_only = true;
  const archive::Archive reread(options);
  CHECK(farm.first_call_runs() > 0 && farm.first_call_runs() < static_cast<long>(n));
  CHECK(reread.size() == farm.first_call_runs());
  std::filesystem::remove(path);
}

}  // namespace

// A data set through farm_evaluator (the default surrogate's under mpirun): every pattern
// goes to the farm, and the rows are the local generate()'s bit for bit, metric columns,
// unstable rows and failures included.
void test_data_set_through_the_farm() {
  for (const bool metrics : {false, true}) {
    data::GenerateOptions o;
    o.n = 40;
    o.seed = 5;
    o.record_metrics = metrics;
    o.threads = 2;
    // Kvc to 3e6: past the stability cliff for some patterns.
    o.domain = data::Domain::arm_default();
    o.domain.variables.back().upper = 3e6;
    const data::Dataset local = data::generate(o);
    RecordingFarm farm(3);
    data::GenerateOptions farmed = o;
    farmed.evaluator = tune::farm_evaluator(farm);
    const data::Dataset remote = data::generate(farmed);
    CHECK(farm.runs() == 40);
    CHECK(local.metric_values.size() == (metrics ? data::recorded_metrics().size() : 0U));
    bool same =
        remote.size() == local.size() && remote.metric_values.size() == local.metric_values.size();
    std::size_t unstable = 0;
    for (std::size_t i = 0; same && i < local.size(); ++i) {
      same = same_bits(remote.criterion[i], local.criterion[i]) &&
             remote.stable[i] == local.stable[i] && remote.reason[i] == local.reason[i];
      if (!local.stable[i]) ++unstable;
    }
    for (std::size_t m = 0; same && m < local.metric_values.size(); ++m) {
      for (std::size_t i = 0; same && i < local.size(); ++i) {
        same = same_bits(remote.metric_values[m][i], local.metric_values[m][i]);
      }
    }
    CHECK(same);
    CHECK(unstable > 0);  // the unstable rows' reasons were compared too
  }
  // A 1 ns wall-clock limit: every row failed, through the farm as here.
  data::GenerateOptions o;
  o.n = 8;
  o.eval_time_limit_s = 1e-9;
  RecordingFarm farm(1);
  o.evaluator = tune::farm_evaluator(farm);
  const data::Dataset d = data::generate(o);
  CHECK(d.failed_count() == 8);
  CHECK(farm.limits().size() == 8 && farm.limits().front() == 1e-9);
}

int main() {
  test_data_set_through_the_farm();
  test_archived_batch_kept_in_pieces();
  test_objective_runs_go_to_the_farm();
  test_run_locally();
  test_oracle_threads();
  test_strategies_through_the_farm();
  return flextune_test::report();
}
