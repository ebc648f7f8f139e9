// Requirements as hard bounds: the constrained minimisation on analytic objectives (where
// the constrained optimum is known exactly), tune() with a custom objective, the built-in
// oracle observing what a requirement needs, and the refusals of a bad problem.
#include <flextune/sim/metric.hpp>
#include <flextune/tune/tune.hpp>

#include "../check.hpp"

#include <cmath>
#include <string>

using namespace flextune;

namespace {

// J(x) = 1 + (x0 − 0.8)² + (x1 − 0.7)² on [0, 1]², with requirement metrics
// r0 = x0 + x1 and r1 = x0. Under r0 ≤ 1 the optimum is the projection of (0.8, 0.7) on
// x0 + x1 = 1: (0.55, 0.45), J = 1.125. Counts its evaluations.
class Bowl final : public tune::Objective {
 public:
  Bowl() : Objective({"kp", "kd"}, {"sum", "first"}) {}
  tune::Evaluation evaluate(const double* x) const override {
    count();
    tune::Evaluation e;
    e.objective = 1 + (x[0] - 0.8) * (x[0] - 0.8) + (x[1] - 0.7) * (x[1] - 0.7);
    e.requirement_values = {x[0] + x[1], x[0]};
    e.feasible = true;
    return e;
  }
};

tune::MinimizeOptions box(tune::Optimizer optimizer, std::vector<double> bounds) {
  tune::MinimizeOptions o;
  o.optimizer = optimizer;
  o.lower = {0, 0};
  o.upper = {1, 1};
  o.requirement_bounds = std::move(bounds);
  o.max_evaluations = 400;
  o.x_tolerance = 1e-7;
  return o;
}

bool has_note(const tune::TuneSummary& s, const std::string& text) {
  for (const auto& n : s.notes) {
    if (n.find(text) != std::string::npos) return true;
  }
  return false;
}

}  // namespace

int main() {
  const Bowl bowl;
  // Unconstrained, the bounds are far: the free optimum (0.8, 0.7).
  {
    const auto r = tune::minimize(bowl, box(tune::Optimizer::cobyla, {10, 10}));
    CHECK(r.feasible);
    CHECK_NEAR(r.x[0], 0.8, 0, 1e-3);
    CHECK_NEAR(r.x[1], 0.7, 0, 1e-3);
  }
  // Active: every method ends on x0 + x1 = 1 at (0.55, 0.45), never beyond it. The penalty
  // (direct-l) and the constraint (cobyla, isres) reach it; the returned point holds.
  // Tolerances: COBYLA aims 0.1 % inside the bound (minimize.cpp) and ends 2e-3 along it;
  // DIRECT-L's 400 points resolve x to about 0.03 here, ISRES's to about 0.01.
  for (auto [optimizer, tolerance] :
       {std::pair{tune::Optimizer::cobyla, 3e-3}, std::pair{tune::Optimizer::direct_l, 5e-2},
        std::pair{tune::Optimizer::isres, 2e-2}}) {
    const auto r = tune::minimize(bowl, box(optimizer, {1.0, 10}));
    CHECK(r.feasible);
    CHECK(r.x[0] + r.x[1] <= 1.0);
    CHECK(r.requirement_values.size() == 2 && r.requirement_values[0] == r.x[0] + r.x[1]);
    CHECK_NEAR(r.objective, 1.125, 0, tolerance * 0.5);
    CHECK_NEAR(r.x[0], 0.55, 0, tolerance);
  }
  // Two active: x0 ≤ 0.3 too moves the optimum to (0.3, 0.7) — on r1 only, r0 = 1 is met.
  {
    const auto r = tune::minimize(bowl, box(tune::Optimizer::cobyla, {1.0, 0.3}));
    CHECK(r.feasible);
    CHECK_NEAR(r.x[0], 0.3, 0, 1e-3);
    CHECK_NEAR(r.x[1], 0.7, 0, 1e-3);
  }
  // Nothing meets r0 ≤ −1: no accepted point; the least-violating one (the origin) is
  // returned, not presented as feasible, with its violation (1 − 0 − 0 … = 1 relative to |−1|).
  {
    const auto r = tune::minimize(bowl, box(tune::Optimizer::cobyla, {-1.0, 10}));
    CHECK(!r.feasible);
    CHECK_NEAR(r.violation, 1.0, 0, 1e-3);
    CHECK_NEAR(r.x[0] + r.x[1], 0.0, 0, 1e-3);
  }
  CHECK_THROWS_WITH(tune::minimize(bowl, box(tune::Optimizer::cobyla, {1.0})),
                    "requirement_bounds has 1 entries for the objective's 2");

  // tune() with the user's objective: the oracle strategies run it, verify on it, report.
  {
    tune::TuneRequest r;
    r.custom_oracle = &bowl;
    r.gains = {"kp", "kd"};
    r.lower = {0, 0};
    r.upper = {1, 1};
    r.requirements = {{"sum", 1.0}};
    r.strategy = tune::Strategy::oracle;
    r.oracle_budget = 200;
    r.oracle_polish_budget = 100;
    const long before = bowl.evaluations();
    const tune::TuneSummary s = tune::tune(r);
    CHECK(s.feasible && s.settled);
    CHECK_NEAR(s.objective_oracle, 1.125, 0, 1e-4);
    CHECK(s.requirements.size() == 1 && s.requirements[0].holds);
    CHECK(s.requirements[0].margin >= 0 && s.requirements[0].margin < 1e-3);
    CHECK(std::isnan(s.requirements[0].surrogate));
    CHECK(s.metrics.empty());  // no built-in oracle, no arm metrics
    CHECK(s.oracle_evaluations == bowl.evaluations() - before);
    CHECK(s.oracle_evaluations <= 200);
    const nlohmann::json j = s.to_json();
    CHECK(j["requirements"]["sum"]["holds"] == true);
    CHECK(j["requirements"]["sum"]["bound"] == 1.0);
    CHECK(j["feasible"] == true);
    CHECK(j["gains"].contains("kp") && j["gains"].contains("kd"));
    CHECK(s.full_report().find("sum") != std::string::npos);

    // Infeasible: the least-violating design, not a success, the requirement named.
    r.requirements = {{"sum", -1.0}};
    const tune::TuneSummary none = tune::tune(r);
    CHECK(!none.feasible);
    CHECK(none.settled);
    CHECK(!none.requirements[0].holds && none.requirements[0].margin < 0);
    CHECK(has_note(none, "violated: sum"));
    CHECK(none.full_report().find("NOT FEASIBLE") != std::string::npos);
    CHECK(none.to_json()["feasible"] == false);

    // Refusals naming what is wrong.
    tune::TuneRequest bad = r;
    bad.requirements = {{"overshoot_percent", 2.0}};
    CHECK_THROWS_WITH(tune::tune(bad), "the custom objective computes only sum, first");
    bad.requirements = {{"sum", 1.0}, {"sum", 2.0}};
    CHECK_THROWS_WITH(tune::tune(bad), "requirement on sum given twice");
    bad.requirements = {{"sum", NAN}};
    CHECK_THROWS_WITH(tune::tune(bad), "the bound must be finite");
    bad = r;
    bad.gains = {"kd", "kp"};
    CHECK_THROWS_WITH(tune::tune(bad), "custom_oracle takes the gains (kp, kd)");
    bad = r;
    bad.objective = {{sim::Metric::itae_error, 1.0}};
    CHECK_THROWS_WITH(tune::tune(bad), "a custom_oracle computes its own");
  }
  // Automatic budgets: the one-gain defaults measured in benchmarks/tune_regret, scaled
  // ones for several gains or requirements (benchmarks/tune_requirements).
  {
    tune::TuneRequest r;
    const tune::Budgets one = tune::resolve_budgets(r);
    CHECK(one.oracle_budget == 16 && one.oracle_polish_budget == 6 && one.refine_budget == 6 &&
          one.surrogate_budget == 200);
    r.oracle_budget = 7;  // a small budget keeps most of it for the global search
    CHECK(tune::resolve_budgets(r).oracle_polish_budget == 2);
    r = {};
    r.gains = {"kp", "kd", "kvc"};
    r.lower = {300, 100, 0};
    r.upper = {800, 400, 1e6};
    const tune::Budgets three = tune::resolve_budgets(r);
    CHECK(three.oracle_budget == 120 && three.oracle_polish_budget == 40 &&
          three.refine_budget == 24 && three.surrogate_budget == 2000);
    r = {};
    r.requirements = {{"overshoot_percent", 2.0}};
    CHECK(tune::resolve_budgets(r).oracle_budget == 40);
    r.refine_budget = 9;
    CHECK(tune::resolve_budgets(r).refine_budget == 9);
  }
  // Refusals of the built-in problem.
  {
    tune::TuneRequest r;
    r.strategy = tune::Strategy::oracle;
    r.requirements = {{"overshoot", 2.0}};
    CHECK_THROWS_WITH(tune::tune(r), "requirement: unknown metric 'overshoot' (expected one of");
    r.requirements = {{"overshoot_percent", 2.0}};
    r.objective = {{sim::Metric::criterion, 0.0}};
    CHECK_THROWS_WITH(tune::tune(r), "objective weight of criterion = 0: must be > 0, within");
    // A weight that makes every J overflow (or vanish) would leave a flat search whose first
    // point came back as "feasible".
    r.objective = {{sim::Metric::settling_time_s, 1e308}};
    CHECK_THROWS_WITH(tune::tune(r), "within [1e-100, 1e100]");
    r.objective = {{sim::Metric::criterion, 5e-324}};
    CHECK_THROWS_WITH(tune::tune(r), "within [1e-100, 1e100]");
    // pd has no Kvc term: tuning it would report a flat direction as an answer.
    r.objective = {{sim::Metric::criterion, 1.0}};
    r.law = "pd";
    CHECK_THROWS_WITH(tune::tune(r), "law 'pd' has no Kvc term");
    r.law = "mpid";
    r.objective = {{sim::Metric::criterion, 1.0}, {sim::Metric::criterion, 2.0}};
    CHECK_THROWS_WITH(tune::tune(r), "objective: metric criterion given twice");
    r.objective = {};
    CHECK_THROWS_WITH(tune::tune(r), "objective: no term");
    r.objective = {{sim::Metric::criterion, 1.0}};
    r.strategy = tune::Strategy::surrogate;
    r.optimizer = tune::Optimizer::lbfgs;
    CHECK_THROWS_WITH(tune::tune(r), "the requirements have none");
    r.optimizer.reset();
    r.strategy = tune::Strategy::oracle;
    r.u_max_V = 0;
    CHECK_THROWS_WITH(tune::tune(r), "u_max_V = 0: must be > 0");
  }
  // The built-in oracle observes what a requirement needs: overshoot and peak |u| are the
  // simulator's own values with the §9 grid on, never NaN.
  {
    const tune::Task task;
    const tune::OracleObjective oracle(
        plant::ArmParams{}, task, {"kvc"}, "mpid", {}, {{sim::Metric::criterion, 1.0}},
        {sim::Metric::overshoot_percent, sim::Metric::peak_abs_command_V,
         sim::Metric::final_error_deg});
    const double kvc = 8e5;
    const tune::Evaluation e = oracle.evaluate(&kvc);
    sim::SimulationOptions so;
    so.theta_ref_rad = task.theta_ref_rad;
    so.time_domain_metrics = true;
    so.secondary_criteria = false;
    plant::ArmParams arm;
    arm.payload_mass_kg = task.payload_mass_kg;
    const auto run = sim::simulate(plant::build_arm(arm), control::MpidLaw({600, 400, kvc}), so);
    CHECK(e.requirement_values[0] == run.criteria.overshoot_percent);
    CHECK(e.requirement_values[1] == run.criteria.peak_abs_command_V);
    CHECK_NEAR(e.requirement_values[2], run.criteria.final_error_rad * 180 / M_PI, 1e-12, 0);
    // DESIGN §4: at Kvc 8e5 the joint overshoots to about 24.7° (≈ 3 %).
    CHECK(e.requirement_values[0] > 2.0 && e.requirement_values[0] < 4.0);
    CHECK_NEAR(e.objective, 7.23167e-4, 1e-5, 0);
    CHECK(e.requirement_excess.empty());  // no settling bound given: no excess of its own

    // Given a settling bound, the oracle reports the settling requirement's own excess (the
    // run's settling-bound excess) at that requirement's place, NaN at the others'.
    sim::SimulationOptions bounded;
    bounded.settling_bound_s = 1.5;
    const tune::OracleObjective settling(
        plant::ArmParams{}, task, {"kvc"}, "mpid", bounded, {{sim::Metric::criterion, 1.0}},
        {sim::Metric::overshoot_percent, sim::Metric::settling_time_s});
    const tune::Evaluation b = settling.evaluate(&kvc);
    so.settling_bound_s = 1.5;
    const auto bounded_run =
        sim::simulate(plant::build_arm(arm), control::MpidLaw({600, 400, kvc}), so);
    CHECK(b.requirement_excess.size() == 2);
    CHECK(std::isnan(b.requirement_excess[0]));
    CHECK(b.requirement_excess[1] == bounded_run.criteria.settling_bound_excess);
    CHECK(b.requirement_values[1] == bounded_run.criteria.settling_time_s);
    CHECK((b.requirement_excess[1] > 0) == (b.requirement_values[1] > 1.5));
  }
  // The built-in three-gain problem on the oracle: settle within 2.5 s, overshoot ≤ 2 %,
  // |u| ≤ 250 V, minimum vibration. Every requirement holds on the oracle at the answer.
  {
    tune::TuneRequest r;
    r.strategy = tune::Strategy::oracle;
    r.gains = {"kp", "kd", "kvc"};
    r.lower = {300, 100, 0};
    r.upper = {800, 400, 1e6};
    r.requirements = {
        {"settling_time_s", 2.5}, {"overshoot_percent", 2.0}, {"peak_abs_command_V", 250}};
    r.oracle_budget = 60;
    r.oracle_polish_budget = 20;
    const tune::TuneSummary s = tune::tune(r);
    std::printf("%s", s.full_report().c_str());
    CHECK(s.feasible);
    for (const auto& q : s.requirements) CHECK(q.holds && q.oracle <= q.upper_bound);
    // The settling bound is active: the criterion alone settles in ~4–6 s with these gains.
    CHECK(s.requirements[0].margin < 0.05);
    CHECK(s.metrics.size() == sim::all_metrics().size());
    // The metrics table shows each requirement's metric as the requirement does.
    for (const auto& q : s.requirements) {
      for (const auto& [name, value] : s.metrics) {
        if (name == q.metric) CHECK(value == q.oracle);
      }
    }
  }
  return flextune_test::report();
}
