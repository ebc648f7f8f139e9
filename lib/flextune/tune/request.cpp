// TuneRequest: the strategies' names, validation and the automatic budgets.
#include <flextune/tune/tune.hpp>
#include <flextune/util/joined.hpp>
#include <flextune/util/named.hpp>
#include <flextune/util/number_text.hpp>
#include <flextune/util/units.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace flextune::tune {

namespace {

constexpr util::Named<Strategy> kStrategies[] = {
    {Strategy::surrogate, "surrogate", ""},
    {Strategy::surrogate_then_oracle, "surrogate-then-oracle", ""},
    {Strategy::oracle, "oracle", ""},
    {Strategy::sweep, "sweep", ""},
    {Strategy::learn, "learn", ""}};

}  // namespace

std::string_view strategy_name(Strategy strategy) {
  return util::entry_of(kStrategies, strategy).name;
}

Strategy parse_strategy(std::string_view name) {
  if (const auto* s = util::entry_named(kStrategies, name)) return s->value;
  throw std::invalid_argument("unknown strategy '" + std::string(name) + "' (expected " +
                              util::joined(util::names_of(kStrategies)) + ")");
}

std::vector<std::string> strategy_names() {
  return util::names_of(kStrategies);
}

std::string learn_budget_problem(int budget) {
  if (budget == 1) {
    return "the learn strategy needs at least 2 runs (its models need two points; its "
           "initial design alone is (n+1)(n+2)/2 runs for n gains, 3 for one)";
  }
  if (budget > kMaxLearnBudget) {
    return "the learn strategy runs at most " + std::to_string(kMaxLearnBudget) +
           " (it refits its models after every run; the oracle strategy takes larger budgets)";
  }
  return "";
}

bool uses_surrogate(Strategy strategy) {
  return strategy == Strategy::surrogate || strategy == Strategy::surrogate_then_oracle;
}

double gain_cap(const std::string& name) {
  if (name == "kp") return kMaxAbsKp_V_per_rad;
  if (name == "kd") return kMaxAbsKd_V_s_per_rad;
  if (name == "kvc") return kMaxAbsKvc_V_s_per_m2;
  throw std::invalid_argument("unknown gain '" + name + "' (expected kp, kd or kvc)");
}

namespace {

void require_budget(const char* name, long value, long low, long cap, const char* why) {
  if (value < low || value > cap) {
    throw std::invalid_argument(std::string(name) + " = " + std::to_string(value) +
                                ": must be >= " + std::to_string(low) +
                                " and <= " + std::to_string(cap) + " (" + why + ")");
  }
}

}  // namespace

Budgets resolve_budgets(const TuneRequest& r) {
  const bool one_gain_plain = r.gains.size() == 1 && r.requirements.empty();
  Budgets b;
  b.surrogate_budget = r.surrogate_budget > 0 ? r.surrogate_budget : one_gain_plain ? 200 : 2000;
  const int one_gain_budget = r.strategy == Strategy::learn ? 30 : 16;
  b.oracle_budget = r.oracle_budget > 0 ? r.oracle_budget
                    : one_gain_plain    ? one_gain_budget
                                        : 40 * static_cast<int>(r.gains.size());
  if (r.oracle_polish_budget >= 0) {
    b.oracle_polish_budget = r.oracle_polish_budget;
  } else {
    b.oracle_polish_budget =
        one_gain_plain ? std::min(6, b.oracle_budget * 3 / 8) : b.oracle_budget / 3;
  }
  b.refine_budget = r.refine_budget > 0 ? r.refine_budget : one_gain_plain ? 6 : 24;
  return b;
}

void TuneRequest::validate() const {
  (void)strategy_name(strategy);
  if (gains.empty()) throw std::invalid_argument("no gain to tune");
  control::Gains probe;
  for (const auto& g : gains) set_gain(probe, g, 0.0);  // rejects unknown names
  for (std::size_t i = 0; i < gains.size(); ++i) {
    for (std::size_t k = 0; k < i; ++k) {
      if (gains[k] == gains[i]) throw std::invalid_argument("gain '" + gains[i] + "' tuned twice");
    }
  }
  if (lower.size() != gains.size() || upper.size() != gains.size()) {
    throw std::invalid_argument("bounds must have one entry per tuned gain");
  }
  for (std::size_t i = 0; i < gains.size(); ++i) {
    const double cap = gain_cap(gains[i]);
    if (!std::isfinite(lower[i]) || !std::isfinite(upper[i]) || !(lower[i] < upper[i]) ||
        std::fabs(lower[i]) > cap || std::fabs(upper[i]) > cap) {
      std::ostringstream out;
      out << "invalid bounds for " << gains[i] << ": [" << lower[i] << ", " << upper[i]
          << "] (must be finite with min < max, and |bound| <= " << cap
          << ": beyond, the simulator's runs turn stiff or diverge at once; see tune.hpp)";
      throw std::invalid_argument(out.str());
    }
  }
  // The fixed gains have the same caps (an oracle run at Kd 1e8 takes 14 s).
  for (const char* name : {"kp", "kd", "kvc"}) {
    if (std::find(gains.begin(), gains.end(), name) != gains.end()) continue;
    const double v = get_gain(task.gains, name), cap = gain_cap(name);
    if (!(std::fabs(v) <= cap)) {
      std::ostringstream out;
      out << name << " = " << v << ": must be finite with |" << name << "| <= " << cap
          << " (beyond, the simulator's runs turn stiff or diverge at once; see tune.hpp)";
      throw std::invalid_argument(out.str());
    }
  }
  // The objective: weights > 0 on distinct metrics; a custom oracle computes its own.
  if (objective.empty())
    throw std::invalid_argument("objective: no term (the default is criterion 1)");
  for (std::size_t i = 0; i < objective.size(); ++i) {
    const std::string name(sim::metric_name(objective[i].metric));
    // Bounded so that no weighted metric overflows or vanishes (a weight of 1e308 makes
    // every J infinite, one of 5e-324 every J zero: the search would be flat).
    if (!(objective[i].weight >= 1e-100 && objective[i].weight <= 1e100)) {
      throw std::invalid_argument("objective weight of " + name + " = " +
                                  util::number_text(objective[i].weight) +
                                  ": must be > 0, within [1e-100, 1e100]");
    }
    for (std::size_t k = 0; k < i; ++k) {
      if (objective[k].metric == objective[i].metric) {
        throw std::invalid_argument("objective: metric " + name + " given twice");
      }
    }
  }
  // The pd law has no vibration term: a tuned Kvc would be a flat direction reported as
  // an answer.
  if (law == "pd" && std::find(gains.begin(), gains.end(), "kvc") != gains.end()) {
    throw std::invalid_argument(
        "law 'pd' has no Kvc term: tune kp and kd with it, or use law mpid or mpid-relay");
  }
  if (custom_oracle != nullptr) {
    if (!(objective.size() == 1 && objective[0].metric == sim::Metric::criterion &&
          objective[0].weight == 1.0)) {
      throw std::invalid_argument(
          "objective terms describe the built-in oracle's objective; a custom_oracle computes "
          "its own (leave objective at its default, criterion 1)");
    }
    if (custom_oracle->gain_names() != gains) {
      const std::string have = util::joined(custom_oracle->gain_names());
      throw std::invalid_argument("custom_oracle takes the gains (" + have +
                                  "), which must equal the tuned gains in order");
    }
  }
  for (std::size_t i = 0; i < requirements.size(); ++i) {
    const Requirement& r = requirements[i];
    if (custom_oracle != nullptr) {
      const auto& names = custom_oracle->requirement_names();
      if (std::find(names.begin(), names.end(), r.metric) == names.end()) {
        const std::string have = util::joined(names);
        throw std::invalid_argument(
            "requirement on '" + r.metric + "': the custom objective computes " +
            (have.empty() ? std::string("no requirement metric") : "only " + have));
      }
    } else {
      try {
        (void)sim::parse_metric(r.metric);
      } catch (const std::invalid_argument& e) {
        throw std::invalid_argument(std::string("requirement: ") + e.what());
      }
    }
    if (!std::isfinite(r.upper_bound)) {
      throw std::invalid_argument("requirement " + r.metric + " <= " +
                                  util::number_text(r.upper_bound) + ": the bound must be finite");
    }
    for (std::size_t k = 0; k < i; ++k) {
      if (requirements[k].metric == r.metric) {
        throw std::invalid_argument("requirement on " + r.metric + " given twice");
      }
    }
  }
  if (optimizer && optimizer_needs_gradient(*optimizer) && !requirements.empty()) {
    throw std::invalid_argument("optimizer '" + std::string(optimizer_name(*optimizer)) +
                                "' follows gradients, and the requirements have none: use "
                                "cobyla, isres or direct-l with requirements");
  }
  if (optimizer && optimizer_needs_gradient(*optimizer) && !uses_surrogate(strategy)) {
    throw std::invalid_argument("optimizer '" + std::string(optimizer_name(*optimizer)) +
                                "' needs a gradient, which the oracle lacks (strategy " +
                                std::string(strategy_name(strategy)) + ")");
  }
  if (strategy == Strategy::learn) {
    if (optimizer) {
      throw std::invalid_argument("optimizer '" + std::string(optimizer_name(*optimizer)) +
                                  "': the learn strategy chooses its points itself (no optimizer)");
    }
    require_budget("learn_batch", learn_batch, 1, 64, "points run together per iteration");
    // Here, not only in LearnOptions: a study check (study --check) validates the request
    // and must refuse what tune would.
    if (const std::string problem = learn_budget_problem(oracle_budget); !problem.empty()) {
      throw std::invalid_argument("oracle_budget = " + std::to_string(oracle_budget) + ": " +
                                  problem);
    }
  }
  if (optimizer && *optimizer == Optimizer::brent && gains.size() != 1) {
    throw std::invalid_argument("optimizer 'brent' minimises over one variable, not " +
                                std::to_string(gains.size()) +
                                " tuned gains: tune one gain, or choose another optimizer");
  }
  // 0 (−1 for the polish) is automatic; see resolve_budgets.
  require_budget("surrogate_budget", surrogate_budget, 0, kMaxSurrogateBudget,
                 "about a second of network evaluations; 0: automatic");
  require_budget("oracle_budget", oracle_budget, 0, kMaxOracleBudget,
                 "about 3 s of oracle runs; 0: automatic");
  if (oracle_polish_budget != -1) {
    const int budget = resolve_budgets(*this).oracle_budget;
    require_budget("oracle_polish_budget", oracle_polish_budget, 0, budget - 1,
                   "the polish is part of oracle_budget and leaves the global search one or "
                   "more; -1: automatic");
  }
  require_budget("refine_budget", refine_budget, 0, kMaxOracleBudget,
                 "about 3 s of oracle runs; 0: automatic");
  require_budget("corrections", corrections, 0, kMaxOracleBudget,
                 "each is one oracle run of the refinement");
  double sweep_evaluations = 1;
  for (std::size_t i = 0; i < gains.size(); ++i) sweep_evaluations *= sweep_points;
  if (sweep_points < 2 || sweep_evaluations > static_cast<double>(kMaxSweepEvaluations)) {
    throw std::invalid_argument("sweep_points = " + std::to_string(sweep_points) +
                                " per gain: must be >= 2 and make " + "at most " +
                                std::to_string(kMaxSweepEvaluations) +
                                " oracle runs in all (points^gains; about 5 minutes)");
  }
  if (!(std::isfinite(kvc_log_offset) && kvc_log_offset >= 0)) {
    throw std::invalid_argument("kvc_log_offset = " + util::number_text(kvc_log_offset) +
                                ": must be finite and >= 0 (0: linear search)");
  }
  if (!(std::isfinite(disagreement_tolerance) && disagreement_tolerance > 0)) {
    throw std::invalid_argument(
        "disagreement_tolerance = " + util::number_text(disagreement_tolerance) +
        ": must be finite and > 0");
  }
  if (!std::isfinite(task.theta_ref_rad)) {
    throw std::invalid_argument("task theta_ref_rad = " + util::number_text(task.theta_ref_rad) +
                                ": must be finite");
  }
  if (!std::isfinite(task.payload_mass_kg)) {
    throw std::invalid_argument(
        "task payload_mass_kg = " + util::number_text(task.payload_mass_kg) + ": must be finite");
  }
  // A zero step has criterion 0 for every gain and no settling band (2 % of 0).
  const double theta_deg = std::fabs(util::rad_to_deg(task.theta_ref_rad));
  if (!(theta_deg >= kMinAbsThetaRef_deg && theta_deg <= kMaxAbsThetaRef_deg)) {
    throw std::invalid_argument("task theta_ref_rad = " + util::number_text(task.theta_ref_rad) +
                                " (" + util::number_text(util::rad_to_deg(task.theta_ref_rad)) +
                                " deg): |theta_ref| must be in [" +
                                util::number_text(kMinAbsThetaRef_deg) + ", " +
                                util::number_text(kMaxAbsThetaRef_deg) + "] deg (see tune.hpp)");
  }
  if (!(std::isfinite(t_final_s) && t_final_s > 0)) {
    throw std::invalid_argument("t_final_s = " + util::number_text(t_final_s) +
                                ": must be finite and > 0");
  }
  if (!(u_max_V > 0)) {
    throw std::invalid_argument("u_max_V = " + util::number_text(u_max_V) +
                                ": must be > 0 (infinity: no actuator limit)");
  }
  arm.validate();
  // The oracle's own rules (a horizon of at least one metrics interval, at most 700 s),
  // checked here so that a request is refused before any work rather than at its first run.
  simulation_options().validate(plant::build_arm(arm));
}

sim::SimulationOptions TuneRequest::simulation_options() const {
  sim::SimulationOptions so;
  so.theta_ref_rad = task.theta_ref_rad;
  so.t_final_s = t_final_s;
  so.max_abs_command_V = u_max_V;
  // A settling-time requirement's bound, for the continuous excess the learn strategy
  // models (Criteria::settling_bound_excess; observed only when the metrics are). A negative
  // bound, which no run meets, has no excess to measure.
  for (const auto& r : requirements) {
    if (r.metric == sim::metric_name(sim::Metric::settling_time_s) && r.upper_bound >= 0) {
      so.settling_bound_s = r.upper_bound + 0.0;  // −0 is 0: one archive key for both
    }
  }
  return so;
}

surrogate::ModelUse TuneRequest::model_use() const {
  surrogate::ModelUse use;
  use.arm = arm;
  use.law = law;
  use.t_final_s = t_final_s;
  use.max_abs_command_V = u_max_V;
  return use;
}

}  // namespace flextune::tune
