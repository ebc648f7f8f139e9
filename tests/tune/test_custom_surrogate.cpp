// A user's own simulator with a network of its own (surrogate-then-oracle): the network is
// trained on the user's runs, its outputs are mapped by name (the criterion and a
// requirement), tune() proposes on it, refines on the user's objective, and reports the
// network's prediction of the requirement beside the oracle's.
#include <flextune/data/dataset.hpp>
#include <flextune/data/design.hpp>
#include <flextune/surrogate/train.hpp>
#include <flextune/tune/tune.hpp>

#include "../check.hpp"

#include <cmath>

using namespace flextune;

namespace {

// The user's simulator, an analytic stand-in: J = 1 + (kp − 0.8)² + (kd − 0.7)² and an
// overshoot of 2 (kp + kd) % on [0, 1]². Under overshoot ≤ 2 % the optimum is the
// projection of (0.8, 0.7) on kp + kd = 1: (0.55, 0.45), J = 1.125.
double own_j(double kp, double kd) {
  return 1 + (kp - 0.8) * (kp - 0.8) + (kd - 0.7) * (kd - 0.7);
}
double own_overshoot(double kp, double kd) {
  return 2 * (kp + kd);
}

class OwnSimulator final : public tune::Objective {
 public:
  OwnSimulator() : Objective({"kp", "kd"}, {"overshoot_percent"}) {}
  tune::Evaluation evaluate(const double* x) const override {
    count();
    tune::Evaluation e;
    e.objective = own_j(x[0], x[1]);
    e.requirement_values = {own_overshoot(x[0], x[1])};
    e.feasible = true;
    return e;
  }
};

// 150 of the user's runs on an LHS of the box, as a data set with its metric column.
data::Dataset own_runs() {
  data::Dataset d;
  d.domain.variables = {{"kp", 0.0, 1.0, "V/rad"}, {"kd", 0.0, 1.0, "V s/rad"}};
  d.source = "own simulator";
  d.metric_names = {"overshoot_percent"};
  d.metric_values.assign(1, {});
  for (const auto& u : data::unit_design(data::DesignKind::lhs, 150, 2, 5)) {
    d.inputs.push_back({u[0], u[1]});
    d.criterion.push_back(own_j(u[0], u[1]));
    d.stable.push_back(1);
    d.index.push_back(static_cast<std::int64_t>(d.inputs.size()) - 1);
    d.metric_values[0].push_back(own_overshoot(u[0], u[1]));
  }
  return d;
}

}  // namespace

int main() {
  surrogate::TrainOptions t;
  t.outputs = {"overshoot_percent"};
  const surrogate::Model model = surrogate::train(own_runs(), t).model;

  const OwnSimulator own;
  tune::TuneRequest r;
  r.custom_oracle = &own;
  r.model = &model;
  r.gains = {"kp", "kd"};
  r.lower = {0, 0};
  r.upper = {1, 1};
  r.requirements = {{"overshoot_percent", 2.0}};
  r.strategy = tune::Strategy::surrogate_then_oracle;
  const tune::TuneSummary s = tune::tune(r);
  std::printf("%s", s.full_report().c_str());

  CHECK(s.feasible && s.fallback == tune::Fallback::none);
  // The refinement ends on the constraint, on the user's objective. COBYLA aims 0.1 %
  // inside the bound: kp + kd ≥ 0.999, and J within λ·0.001 = 5e-4 of 1.125 (measured:
  // 2e-5 and 4e-5).
  CHECK_NEAR(s.objective_oracle, 1.125, 0, 5e-4);
  CHECK_NEAR(s.gains[0] + s.gains[1], 1.0, 0, 1e-3);
  CHECK(s.requirements.size() == 1 && s.requirements[0].holds);
  // The network's own values at the answer are reported (not NaN): trained on 150 runs of
  // a quadratic and a plane, they agree with the user's (measured: 1e-5 and 4e-5 relative;
  // 1e-3 leaves room for another platform's rounding in the training).
  CHECK_NEAR(s.objective_surrogate, s.objective_oracle, 1e-3, 0);
  CHECK_NEAR(s.requirements[0].surrogate, s.requirements[0].oracle, 1e-3, 0);
  // Every oracle run is the user's: its check of the proposal, the corrected steps and the
  // refinement (no metrics run: a custom oracle has no arm metrics).
  CHECK(s.oracle_evaluations == own.evaluations());
  CHECK(s.metrics.empty());
  long staged = 0;
  for (const tune::StageReport& stage : s.stages) {
    if (stage.evaluator == tune::Evaluator::oracle) staged += stage.evaluations;
  }
  CHECK(staged + 1 == s.oracle_evaluations);
  CHECK(s.stages.size() >= 3 && s.stages[2].stage == tune::Stage::corrected_steps);
  return flextune_test::report();
}
