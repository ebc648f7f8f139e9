// tune() must never hand back a wrong gain as a success: several gains at once, verified
// on the oracle; the surrogate-then-oracle fallbacks, each forced; settled-only answers;
// a note at a bound; and the request's caps.
#include <flextune/io/json_file.hpp>
#include <flextune/tune/tune.hpp>

#include "check.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>

using namespace flextune;
constexpr double kDeg = 3.14159265358979323846 / 180.0;

namespace {

bool has_note(const tune::TuneSummary& r, const std::string& text) {
  for (const auto& n : r.notes) {
    if (n.find(text) != std::string::npos) return true;
  }
  return false;
}

// The test model with its classifier replaced by a constant stable probability.
surrogate::Model with_constant_classifier(double p) {
  std::ifstream in(FLEXTUNE_TEST_MODEL);
  nlohmann::json j = nlohmann::json::parse(in);
  j["classifier"] = {{"kind", "constant"}, {"stable_probability", p}};
  return surrogate::Model::from_json(j, "test model, constant classifier");
}

}  // namespace

int main() {
  const surrogate::Model model = surrogate::Model::load(FLEXTUNE_TEST_MODEL);

  // Several gains at once, on the oracle: the answer is settled and its reported criterion
  // is the simulator's at the reported gains; it beats the box's centre.
  {
    tune::TuneRequest r;
    r.strategy = flextune::tune::parse_strategy("oracle");
    r.gains = {"kp", "kd", "kvc"};
    r.lower = {300, 100, 0};
    r.upper = {800, 400, 1e6};
    r.oracle_budget = 60;
    r.oracle_polish_budget = 20;
    const tune::TuneSummary got = tune::tune(r);
    std::printf("kp %g kd %g kvc %g: C %g (%ld oracle runs)\n", got.gains[0], got.gains[1],
                got.gains[2], got.objective_oracle, got.oracle_evaluations);
    CHECK(got.feasible && got.settled && got.gains.size() == 3);
    CHECK(got.kvc == got.gains[2]);
    CHECK(got.oracle_evaluations <= 61);  // the budget, and the report's all-metrics run
    const tune::OracleObjective oracle(r.arm, r.task, r.gains);
    const tune::Evaluation at_answer = oracle.evaluate(got.gains.data());
    CHECK(at_answer.feasible);
    CHECK(at_answer.objective == got.objective_oracle);
    const double centre[] = {550, 250, 5e5};
    CHECK(got.objective_oracle < oracle.evaluate(centre).objective);
    for (std::size_t i = 0; i < 3; ++i)
      CHECK(got.gains[i] >= r.lower[i] && got.gains[i] <= r.upper[i]);
    // The sweep over three gains is the full grid: 3³ runs (and the report's run).
    r.strategy = flextune::tune::parse_strategy("sweep");
    r.sweep_points = 3;
    CHECK(tune::tune(r).oracle_evaluations == 27 + 1);
  }
  // Two gains with the surrogate first: verified on the oracle too.
  {
    tune::TuneRequest r;
    r.model = &model;
    r.gains = {"kd", "kvc"};
    r.lower = {100, 0};
    r.upper = {400, 1e6};
    const tune::TuneSummary got = tune::tune(r);
    CHECK(got.feasible && got.settled);
    const tune::OracleObjective oracle(r.arm, r.task, r.gains);
    CHECK(oracle.evaluate(got.gains.data()).objective == got.objective_oracle);
  }

  // Fallbacks of surrogate-then-oracle, each forced; the answer is then the oracle
  // strategy's, after the one oracle run that checked the proposal.
  tune::TuneRequest oracle_only;
  oracle_only.strategy = flextune::tune::parse_strategy("oracle");
  const tune::TuneSummary direct = tune::tune(oracle_only);
  {  // the network and the simulator disagree beyond the tolerance
    tune::TuneRequest r;
    r.model = &model;
    r.disagreement_tolerance = 1e-12;
    const tune::TuneSummary got = tune::tune(r);
    CHECK(got.fallback == tune::Fallback::disagreement);
    // The stages account for every oracle run but the proposal's check and the metrics run:
    // the surrogate's search and polish, then the oracle strategy's search and polish.
    long staged = 0;
    for (const tune::StageReport& s : got.stages) {
      if (s.evaluator == tune::Evaluator::oracle) staged += s.evaluations;
    }
    CHECK(staged + 2 == got.oracle_evaluations);
    CHECK(got.stages.size() == 4 && got.stages[2].stage == tune::Stage::search &&
          got.stages[2].evaluator == tune::Evaluator::oracle &&
          got.stages[2].optimizer == tune::Optimizer::direct_l);
    CHECK(has_note(got, "disagrees with the oracle"));
    CHECK(got.oracle_evaluations == direct.oracle_evaluations + 1);
    CHECK(got.objective_oracle == direct.objective_oracle);
  }
  {  // the network finds no stable gain
    const surrogate::Model never = with_constant_classifier(0.0);
    tune::TuneRequest r;
    r.model = &never;
    const tune::TuneSummary got = tune::tune(r);
    CHECK(got.fallback == tune::Fallback::no_stable_proposal);
    CHECK(
        has_note(got, "the surrogate predicts no stable gain in bounds; fell back to the oracle"));
    CHECK(got.feasible && got.objective_oracle == direct.objective_oracle);
  }
  {  // the network's proposal diverges on the oracle: at 25 deg, 0.25 kg, Kp 800, Kd 100
     // every Kvc in [8e5, 1e6] diverges (simulate shows it), yet the classifier says stable
    const surrogate::Model always = with_constant_classifier(1.0);
    tune::TuneRequest r;
    r.model = &always;
    r.task.theta_ref_rad = 25 * kDeg;
    r.task.payload_mass_kg = 0.25;
    r.task.gains = {800, 100, 0};
    r.lower = {8e5};
    r.upper = {1e6};
    const tune::TuneSummary got = tune::tune(r);
    CHECK(got.fallback == tune::Fallback::proposal_unstable);
    CHECK(has_note(got, "the surrogate's proposal is unstable on the oracle"));
    tune::TuneRequest o = r;
    o.strategy = flextune::tune::parse_strategy("oracle");
    o.model = nullptr;
    CHECK(got.oracle_evaluations == tune::tune(o).oracle_evaluations + 1);
    CHECK(!got.feasible);  // and it says so, rather than returning the proposal
  }

  // Only settled runs count: at Kd 1e5 every Kvc's joint creeps (stable, never settles).
  {
    tune::TuneRequest r;
    r.strategy = flextune::tune::parse_strategy("sweep");
    r.sweep_points = 6;
    r.task.gains.kd_V_s_per_rad = 1e5;
    const tune::TuneSummary got = tune::tune(r);
    CHECK(!got.feasible && !got.settled);
    CHECK(has_note(got, "no settled gain found in bounds"));
    const tune::OracleObjective oracle(r.arm, r.task, {"kvc"});
    const double zero = 0;
    const tune::Evaluation e = oracle.evaluate(&zero);
    CHECK(e.stable() && !e.feasible && e.unsettled);
    CHECK(e.reason.find("not settled") != std::string::npos);
  }

  // An optimum cut off by a bound is named with the bound; an interior one is not.
  {
    tune::TuneRequest r;
    r.strategy = flextune::tune::parse_strategy("oracle");
    r.upper = {1e5};
    const tune::TuneSummary got = tune::tune(r);
    CHECK(got.at_bound.size() == 1 && got.at_bound[0] == "kvc");
    CHECK(has_note(got, "is within 1 % of its upper bound 100000"));
    CHECK(direct.at_bound.empty());
  }

  // The request's rules, each naming the field, the value and the rule.
  tune::TuneRequest bad;
  bad.task.theta_ref_rad = 0;
  CHECK_THROWS_WITH(bad.validate(),
                    "theta_ref_rad = 0 (0 deg): |theta_ref| must be in [0.001, 360] deg");
  bad.task.theta_ref_rad = 7;  // 401 deg
  CHECK_THROWS_WITH(bad.validate(), "|theta_ref| must be in [0.001, 360] deg");
  bad = {};
  bad.t_final_s = 1e-4;  // the simulator's own rule, before any run
  CHECK_THROWS_WITH(bad.validate(), "t_final_s = 0.0001: must be >= metrics_interval_s");
  bad = {};
  bad.upper = {1e308};
  CHECK_THROWS_WITH(bad.validate(), "|bound| <= 1e+09");
  bad = {};
  bad.gains = {"kd"};
  bad.lower = {100};
  bad.upper = {2e5};
  CHECK_THROWS_WITH(bad.validate(), "invalid bounds for kd: [100, 200000]");
  bad = {};
  bad.task.gains.kp_V_per_rad = 1e7;
  CHECK_THROWS_WITH(bad.validate(), "kp = 1e+07: must be finite with |kp| <= 1e+06");
  bad = {};
  bad.oracle_budget = 1000000000;
  CHECK_THROWS_WITH(bad.validate(), "oracle_budget = 1000000000: must be >= 0 and <= 1000");
  bad = {};
  bad.oracle_budget = 20;
  bad.oracle_polish_budget = 20;
  CHECK_THROWS_WITH(bad.validate(), "oracle_polish_budget = 20: must be >= 0 and <= 19");
  bad = {};  // automatic: 16 for one gain
  bad.oracle_polish_budget = 16;
  CHECK_THROWS_WITH(bad.validate(), "oracle_polish_budget = 16: must be >= 0 and <= 15");
  bad = {};
  bad.refine_budget = -1;
  CHECK_THROWS_WITH(bad.validate(), "refine_budget = -1: must be >= 0");
  bad = {};
  bad.gains = {"kp", "kd", "kvc"};
  bad.lower = {300, 100, 0};
  bad.upper = {800, 400, 1e6};
  bad.sweep_points = 50;  // 125 000 runs
  CHECK_THROWS_WITH(bad.validate(), "sweep_points = 50 per gain");
  return flextune_test::report();
}
