// Robust tuning (tune/robust.hpp, tune/uncertainty.hpp): the sample sets and measures on
// exact values, Brent's method on an analytic function, and tune_robust against brute
// force on the simulator: the sweep's answer is the argmin of the measure computed here
// from single runs, the worst-point search finds an end of the range no sample covers,
// requirements hold at every sample, and the network's loop lands on the brute-force
// optimum of its own set.
#include <flextune/tune/robust.hpp>

#include "../check.hpp"
#include "../dense_optimum.hpp"
#include "robust_problem.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

using namespace flextune;

namespace {

void test_sample_points() {
  tune::UncertaintySet set;
  set.parameters = {{"payload_kg", 0.25, 0.5}};
  // Grid of 10: both ends exactly, equal steps.
  const auto grid = tune::sample_points(set);
  CHECK(grid.size() == 10);
  CHECK(grid.front()[0] == 0.25 && grid.back()[0] == 0.5);
  for (std::size_t i = 0; i < grid.size(); ++i) {
    CHECK_NEAR(grid[i][0], 0.25 + 0.25 * static_cast<double>(i) / 9, 1e-15, 0);
  }
  // Two parameters at 20 samples: ⌈√20⌉ = 5 per axis, 25 points, the first axis slowest.
  set.parameters.push_back({"EI", 5, 7});
  set.samples = 20;
  const auto grid2 = tune::sample_points(set);
  CHECK(grid2.size() == 25);
  CHECK(grid2[0] == (std::vector<double>{0.25, 5}) && grid2[1] == (std::vector<double>{0.25, 5.5}));
  CHECK(grid2[24] == (std::vector<double>{0.5, 7}));
  // LHS: one point per stratum of each axis; the corners added (none is an LHS point).
  set.sampling = tune::Sampling::lhs;
  set.samples = 8;
  set.corners = true;
  const auto lhs = tune::sample_points(set);
  CHECK(lhs.size() == 12);
  for (std::size_t axis = 0; axis < 2; ++axis) {
    std::vector<int> strata(8, 0);
    for (std::size_t i = 0; i < 8; ++i) {
      const auto& q = set.parameters[axis];
      const double u = (lhs[i][axis] - q.lower) / (q.upper - q.lower);
      ++strata[std::min(7, static_cast<int>(u * 8))];
    }
    CHECK(std::all_of(strata.begin(), strata.end(), [](int n) { return n == 1; }));
  }
  CHECK(lhs[8] == (std::vector<double>{0.25, 5}) && lhs[11] == (std::vector<double>{0.5, 7}));
  // A grid's corners are in it already: none is added twice.
  set.sampling = tune::Sampling::grid;
  CHECK(tune::sample_points(set).size() == 9);  // ⌈√8⌉ = 3 per axis
}

void test_measures() {
  const std::vector<double> j = {3, 1, 4, 1, 5, 9, 2, 6, 5, 3};  // mean 3.9
  tune::RobustObjectiveSpec s;
  CHECK(s.aggregate(j) == 9);
  s.measure = tune::RobustMeasure::mean;
  CHECK_NEAR(s.aggregate(j), 3.9, 1e-15, 0);
  s.measure = tune::RobustMeasure::mean_plus_k_std;
  s.k = 2;
  // Population variance: Σ(j − 3.9)²/10 = 5.49.
  CHECK_NEAR(s.aggregate(j), 3.9 + 2 * std::sqrt(5.49), 1e-14, 0);
  s.measure = tune::RobustMeasure::cvar;
  s.alpha = 0.8;  // ⌈0.2 · 10⌉ = 2 worst: (9 + 6)/2, not 3 worst after rounding 0.2·10
  CHECK(s.aggregate(j) == 7.5);
  s.alpha = 0.75;  // ⌈2.5⌉ = 3: (9 + 6 + 5)/3
  CHECK_NEAR(s.aggregate(j), 20.0 / 3, 1e-15, 0);
  for (const char* name : {"worst-case", "mean", "mean+2std", "cvar:0.8", "mean+0.5std"}) {
    CHECK(tune::parse_robust_measure(name).name() == name);
  }
  CHECK_THROWS_WITH(tune::parse_robust_measure("cvar:0"), "alpha must be in (0, 1)");
  CHECK_THROWS_WITH(tune::parse_robust_measure("mean+-1std"), "k must be in (0, 100]");
  CHECK_THROWS_WITH(tune::parse_robust_measure("cvar:0.8x"), "'0.8x' is not a number");
}

// J = 2 + (x − 0.3)² · (1 + x) on [0, 1]: Brent from 0.9 reaches the minimum at x*, where
// 2(x − 0.3)(1 + x) + (x − 0.3)² = 0 → x* = 0.3.
class Cup final : public tune::Objective {
 public:
  Cup() : Objective({"kvc"}) {}
  tune::Evaluation evaluate(const double* x) const override {
    count();
    tune::Evaluation e;
    e.objective = 2 + (x[0] - 0.3) * (x[0] - 0.3) * (1 + x[0]);
    e.feasible = true;
    return e;
  }
};

void test_brent() {
  const Cup cup;
  tune::MinimizeOptions o;
  o.optimizer = tune::Optimizer::brent;
  o.lower = {0};
  o.upper = {1};
  o.start = {0.9};
  o.max_evaluations = 40;
  o.x_tolerance = 1e-6;
  const tune::MinimizeResult r = tune::minimize(cup, o);
  CHECK_NEAR(r.x[0], 0.3, 0, 1e-5);
  CHECK(r.termination == tune::Termination::x_tolerance);
  // Parabolic steps converge superlinearly: golden section alone needs ~29 steps to 1e-6.
  CHECK(r.evaluations <= 15);
  o.max_evaluations = 3;
  CHECK(tune::minimize(cup, o).termination == tune::Termination::budget);
  tune::MinimizeOptions two = o;
  two.lower = {0, 0};
  two.upper = {1, 1};
  two.start.clear();
  CHECK_THROWS_WITH(tune::minimize(tune::OracleObjective({}, {}, {"kp", "kvc"}), two),
                    "optimizer 'brent' minimises over one variable, not 2");
}

// The problem of the loop tests (robust_problem.hpp).
tune::RobustRequest problem(tune::Strategy strategy) {
  return flextune_test::robust_problem(strategy);
}

// J at one payload and Kvc, from a single run of the simulator.
double single_run(const tune::RobustRequest& r, double payload_kg, double kvc) {
  plant::ArmParams arm = r.nominal.arm;
  arm.payload_mass_kg = payload_kg;
  tune::Task task = r.nominal.task;
  task.payload_mass_kg = payload_kg;
  const tune::Evaluation e = tune::OracleObjective(arm, task, {"kvc"}).evaluate(&kvc);
  return e.feasible ? e.objective : std::numeric_limits<double>::infinity();
}

// The sweep over the robust objective is the argmin of the measure of single runs on the
// same samples: every piece of the fold (the set, the aggregation, the report) is checked.
void test_sweep_matches_brute_force() {
  tune::RobustRequest r = problem(tune::Strategy::sweep);
  r.nominal.sweep_points = 9;
  r.robust = tune::parse_robust_measure("cvar:0.75");
  r.uncertainty.samples = 5;  // Mt 0.25, 0.3125, 0.375, 0.4375, 0.5
  const tune::RobustSummary s = tune::tune_robust(r);
  double best = std::numeric_limits<double>::infinity(), best_kvc = -1;
  for (int k = 0; k < 9; ++k) {
    const double kvc = 1e6 * k / 8;
    std::vector<double> j;
    for (int i = 0; i < 5; ++i) j.push_back(single_run(r, 0.25 + 0.0625 * i, kvc));
    const double value = r.robust.aggregate(j);  // ⌈0.25 · 5⌉ = 2 worst
    if (value < best) best = value, best_kvc = kvc;
  }
  CHECK(s.tuned.feasible);
  CHECK(s.tuned.gains.size() == 1 && s.tuned.gains[0] == best_kvc);
  CHECK_NEAR(s.robust_objective_samples, best, 1e-12, 0);
  CHECK(s.samples.size() == 5);
  // The nominal point's J at the answer, one run at Mt 0.375.
  CHECK_NEAR(s.tuned.objective_oracle, single_run(r, 0.375, best_kvc), 1e-12, 0);
  // The verification set: for CVaR_0.75 the least N ≥ 26 with 0.25 (N − 1) whole, 29 grid
  // points, ends included; its measure is the reported one.
  CHECK(s.verification.size() == 29);
  std::vector<double> dense;
  for (int i = 0; i < 29; ++i) dense.push_back(single_run(r, 0.25 + 0.25 * i / 28, best_kvc));
  CHECK_NEAR(s.robust_objective_oracle, r.robust.aggregate(dense), 1e-9, 0);
}

// The curve's points span the range exactly: its last point is the upper end, not
// lower + (upper − lower) · 25/25, which for [0.2, 0.6] is 0.6000000000000001 (outside a
// network's domain, which then refused the whole study).
void test_curve_ends_exactly() {
  tune::RobustRequest r = problem(tune::Strategy::sweep);
  r.nominal.sweep_points = 2;
  r.uncertainty.parameters = {{"payload_kg", 0.2, 0.6}};
  r.uncertainty.samples = 2;
  r.curve_points = 26;  // the default
  const tune::RobustSummary s = tune::tune_robust(r);
  CHECK(s.robust_curve.values.size() == 26);
  CHECK(s.robust_curve.values.front() == 0.2 && s.robust_curve.values.back() == 0.6);
  for (double v : s.robust_curve.values) CHECK(v >= 0.2 && v <= 0.6);
  volatile double k = 25;                   // the last point, as the formula had it
  CHECK(0.2 + (0.6 - 0.2) * k / 25 > 0.6);  // the rounding the last point avoids
}

// Two LHS samples lie inside the range; J grows with the payload here (measured: 1.6e-5 at
// 0.25 to 3.7e-5 at 0.5 kg, Kvc 5e5), so the worst case is at 0.5, which no sample covers.
// The search finds it, it joins the set, and the reported worst case is J there.
void test_worst_point_search() {
  tune::RobustRequest r = problem(tune::Strategy::oracle);
  r.uncertainty.sampling = tune::Sampling::lhs;
  r.uncertainty.samples = 2;
  r.uncertainty.seed = 3;
  const tune::RobustSummary s = tune::tune_robust(r);
  CHECK(s.tuned.feasible);
  for (const auto& sample : s.samples) {
    if (!sample.added) CHECK(sample.parameters[0] < 0.5 - 0.01);
  }
  CHECK(s.rounds.size() >= 2 && s.rounds.front().added);
  CHECK_NEAR(s.worst_case_parameters[0], 0.5, 0, 1e-3 * 0.25);
  const double at_end = single_run(r, 0.5, s.tuned.gains[0]);
  // The worst point lies within 0.1 % of the range of the end: J there within 0.1 %.
  CHECK_NEAR(s.worst_case_objective, at_end, 1e-3, 0);
  CHECK(s.robust_objective_oracle >= at_end * (1 - 1e-3));
  // Every run counted: the stages' oracle runs and the nominal point add up.
  long staged = 0;
  for (const auto& st : s.tuned.stages)
    staged += st.evaluator == tune::Evaluator::oracle ? st.evaluations : 0;
  CHECK(s.tuned.oracle_evaluations >= staged);
}

// Requirements at every sample: the reported value is the worst over the set and the
// verification set, each point's own run meets the bound, and the worst is the largest.
void test_requirements_every_sample() {
  tune::RobustRequest r = problem(tune::Strategy::oracle);
  r.nominal.gains = {"kd", "kvc"};
  r.nominal.lower = {150, 0};
  r.nominal.upper = {400, 1e6};
  r.nominal.requirements = {{"settling_time_s", 2.6}};
  r.uncertainty.samples = 4;
  const tune::RobustSummary s = tune::tune_robust(r);
  CHECK(s.tuned.feasible);
  CHECK(s.tuned.requirements.size() == 1 && s.tuned.requirements[0].holds);
  // The worst case checks requirements on the 26-point verification set as well.
  CHECK(s.verification.size() == 26);
  std::vector<tune::RobustSample> points = s.samples;
  points.insert(points.end(), s.verification.begin(), s.verification.end());
  double worst = 0;
  for (const auto& sample : points) {
    plant::ArmParams arm = r.nominal.arm;
    arm.payload_mass_kg = sample.parameters[0];
    tune::Task task = r.nominal.task;
    task.payload_mass_kg = sample.parameters[0];
    const tune::OracleObjective oracle(arm, task, {"kd", "kvc"}, "mpid", {},
                                       {{sim::Metric::criterion, 1.0}},
                                       {sim::Metric::settling_time_s});
    const tune::Evaluation e = oracle.evaluate(s.tuned.gains.data());
    CHECK(e.feasible && e.requirement_values[0] <= 2.6);
    worst = std::max(worst, e.requirement_values[0]);
  }
  CHECK(s.tuned.requirements[0].oracle == worst);
}

// The worst case over a fixed set of payloads, from single runs, as an objective of Kvc.
class WorstOverSet final : public tune::Objective {
 public:
  WorstOverSet(const tune::RobustRequest& r, std::vector<std::vector<double>> set)
      : Objective({"kvc"}), r_(r), set_(std::move(set)) {}
  tune::Evaluation evaluate(const double* kvc) const override {
    count();
    tune::Evaluation e;
    e.objective = 0;
    for (const auto& p : set_) e.objective = std::max(e.objective, single_run(r_, p[0], *kvc));
    e.feasible = std::isfinite(e.objective);
    return e;
  }

 private:
  const tune::RobustRequest& r_;
  std::vector<std::vector<double>> set_;
};

// The network's loop (a weak 60-pattern test model, corrected per sample on the oracle)
// against the brute-force optimum of the measure over its own set (a 201-point Kvc sweep
// and a golden-section search of single runs): within 0.5 % (measured 0.0x %).
void test_network_loop_regret() {
  const surrogate::Model model = surrogate::Model::load(FLEXTUNE_TEST_MODEL);
  tune::RobustRequest r = problem(tune::Strategy::surrogate_then_oracle);
  r.nominal.model = &model;
  const tune::RobustSummary s = tune::tune_robust(r);
  CHECK(s.tuned.feasible);
  const WorstOverSet over_set(r, tune::sample_points(r.uncertainty));
  double best_kvc = 0;
  const double best = flextune_test::dense_kvc_optimum(over_set, &best_kvc);
  const double regret = s.robust_objective_samples / best - 1;
  std::fprintf(stderr, "network loop: regret %.4f %%, %ld oracle runs\n", 100 * regret,
               s.tuned.oracle_evaluations);
  CHECK(regret >= -1e-9 && regret <= 5e-3);
}

void test_refusals() {
  tune::RobustRequest r = problem(tune::Strategy::surrogate_then_oracle);
  r.uncertainty.parameters = {{"EI", 5, 7}};
  CHECK_THROWS_WITH(r.validate(), "uncertain.EI: the network has no input for EI");
  r = problem(tune::Strategy::oracle);
  r.robust.measure = tune::RobustMeasure::cvar;
  r.robust.alpha = std::nan("");
  CHECK_THROWS_WITH(r.validate(), "alpha must be in (0, 1)");
  r.robust.measure = tune::RobustMeasure::mean_plus_k_std;
  r.robust.k = -1;
  CHECK_THROWS_WITH(r.validate(), "robust 'mean+-1std': k must be in (0, 100]");
  r = problem(tune::Strategy::oracle);
  r.curve_points = 1;
  CHECK_THROWS_WITH(r.validate(), "curve_points = 1: must be 0 (none) or in 2..1000");
  r = problem(tune::Strategy::oracle);
  r.uncertainty.parameters = {{"zeta", 0.5, 1.5}};
  CHECK_THROWS_WITH(r.validate(), "the plant there is invalid");
  r = problem(tune::Strategy::oracle);
  r.uncertainty.parameters.push_back({"payload_kg", 0.3, 0.4});
  CHECK_THROWS_WITH(r.validate(), "uncertain parameter 'payload_kg' is given twice");
  r = problem(tune::Strategy::surrogate);
  CHECK_THROWS_WITH(tune::tune_robust(r), "strategy 'surrogate' needs a surrogate model");
  // A network made for another plant is refused, as tune() refuses it.
  const surrogate::Model model = surrogate::Model::load(FLEXTUNE_TEST_MODEL);
  r.nominal.model = &model;
  r.nominal.arm.flexural_rigidity_N_m2 = 5;
  CHECK_THROWS_WITH(tune::tune_robust(r), "was trained for plant EI = 6.3, this run uses EI = 5");
}

}  // namespace

int main() {
  test_sample_points();
  test_measures();
  test_brent();
  test_sweep_matches_brute_force();
  test_curve_ends_exactly();
  test_worst_point_search();
  test_requirements_every_sample();
  test_network_loop_regret();
  test_refusals();
  return flextune_test::report();
}
