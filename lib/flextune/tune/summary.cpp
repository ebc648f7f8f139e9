// TuneSummary's reports: brief and full text for people, JSON for programs (DESIGN §8).
#include <flextune/io/json_file.hpp>
#include <flextune/tune/tune.hpp>
#include <flextune/util/named.hpp>

#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

namespace flextune::tune {

namespace {

using util::Named;

constexpr Named<Evaluator> kEvaluators[] = {{Evaluator::surrogate, "surrogate", ""},
                                            {Evaluator::oracle, "oracle", ""}};
constexpr Named<Stage> kStages[] = {{Stage::search, "search", ""},
                                    {Stage::polish, "polish", ""},
                                    {Stage::corrected_steps, "corrected-steps", ""},
                                    {Stage::refinement, "refinement", ""},
                                    {Stage::worst_search, "worst-point-search", ""},
                                    {Stage::learning_loop, "learning-loop", ""}};
constexpr Named<Fallback> kFallbacks[] = {
    {Fallback::none, "none", "no fallback"},
    {Fallback::no_stable_proposal, "no-stable-proposal",
     "the surrogate predicts no stable gain in bounds"},
    {Fallback::proposal_unstable, "proposal-unstable",
     "the surrogate's proposal is unstable on the oracle"},
    {Fallback::proposal_unsettled, "proposal-unsettled",
     "the surrogate's proposal does not settle on the oracle"},
    {Fallback::disagreement, "disagreement", "the surrogate disagrees with the oracle"},
    {Fallback::no_feasible_refinement, "no-feasible-refinement",
     "no design near the surrogate's proposal meets every requirement on the oracle"},
};

std::string shown(double v) {
  if (std::isnan(v)) return "-";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.6g", v);
  return buffer;
}

std::string verdict(const TuneSummary& s) {
  if (s.feasible) return s.requirements.empty() ? "stable and settled" : "every requirement holds";
  if (!s.stable) return "UNSTABLE";
  if (!s.settled) return "stable but NOT SETTLED";
  std::string v = "VIOLATES";
  for (const auto& r : s.requirements) {
    if (!r.holds) v += " " + r.metric;
  }
  return v;
}

void cost_lines(const TuneSummary& s, std::ostringstream& out) {
  out << "cost: " << s.oracle_evaluations << " oracle and " << s.surrogate_evaluations
      << " surrogate evaluations, " << shown(s.wall_time_s) << " s (" << strategy_name(s.strategy)
      << ")\n";
  out << "stages: " << s.stages_text() << "\n";
  out << "termination: " << termination_description(s.termination) << "\n";
  for (const auto& n : s.notes) out << "note: " << n << "\n";
  // Last, so that the lines above read as they do without an archive.
  if (s.archive_hits > 0) {
    out << "archive: " << s.archive_hits << " of the " << s.oracle_evaluations
        << " oracle evaluations read from the archive, " << s.oracle_runs << " run\n";
  }
}

}  // namespace

std::string_view evaluator_name(Evaluator evaluator) {
  return util::entry_of(kEvaluators, evaluator).name;
}
std::string_view stage_name(Stage stage) {
  return util::entry_of(kStages, stage).name;
}
std::string_view fallback_name(Fallback fallback) {
  return util::entry_of(kFallbacks, fallback).name;
}
std::string_view fallback_description(Fallback fallback) {
  return util::entry_of(kFallbacks, fallback).description;
}

std::string TuneSummary::stages_text() const {
  std::string text;
  for (const StageReport& r : stages) {
    if (!text.empty()) text += " > ";
    text += std::string(evaluator_name(r.evaluator)) + " ";
    if (r.stage == Stage::learning_loop) {
      text += std::string(stage_name(r.stage));  // the loop has no optimizer of its own
    } else {
      if (r.stage != Stage::search && r.stage != Stage::polish)
        text += std::string(stage_name(r.stage)) + "/";
      text += std::string(optimizer_name(r.optimizer));
    }
    // Appended piece by piece: `" " + std::to_string(...)` draws a false -Wrestrict from
    // GCC 12's inlined basic_string::insert.
    text += ' ';
    text += std::to_string(r.evaluations);
    text += " (";
    text += termination_name(r.termination);
    text += ')';
  }
  return text;
}

std::string TuneSummary::brief_report() const {
  std::ostringstream out;
  if (!settled) out << "no settled gain found in bounds; the best point seen:\n";
  for (std::size_t i = 0; i < gains.size(); ++i) {
    out << gain_names[i] << " = " << shown(gains[i]) << "\n";
  }
  out << "objective on the oracle " << shown(objective_oracle);
  if (std::isfinite(objective_surrogate))
    out << ", on the surrogate " << shown(objective_surrogate);
  out << ", " << verdict(*this) << "\n";
  cost_lines(*this, out);
  return out.str();
}

std::string TuneSummary::full_report() const {
  std::ostringstream out;
  out << (feasible ? "FEASIBLE" : "NOT FEASIBLE") << ": " << verdict(*this) << "\n";
  out << "gains:\n";
  for (std::size_t i = 0; i < gains.size(); ++i) {
    bool near_bound = false;
    for (const auto& b : at_bound) near_bound = near_bound || b == gain_names[i];
    out << "  " << gain_names[i] << " = " << shown(gains[i])
        << (near_bound ? "   (within 1 % of a bound)" : "") << "\n";
  }
  out << "objective: oracle " << shown(objective_oracle) << ", surrogate "
      << shown(objective_surrogate) << "\n";
  if (!requirements.empty()) {
    char line[160];
    std::snprintf(line, sizeof line, "  %-22s %12s %12s %12s %12s  %s\n", "requirement", "bound",
                  "oracle", "surrogate", "margin", "verdict");
    out << "requirements (upper bounds):\n" << line;
    for (const auto& r : requirements) {
      std::snprintf(line, sizeof line, "  %-22s %12s %12s %12s %12s  %s\n", r.metric.c_str(),
                    shown(r.upper_bound).c_str(), shown(r.oracle).c_str(),
                    shown(r.surrogate).c_str(), shown(r.margin).c_str(),
                    r.holds ? "holds" : "VIOLATED");
      out << line;
    }
  }
  if (!metrics.empty()) {
    out << "metrics at the answer (oracle):\n";
    for (const auto& [name, value] : metrics) {
      char line[96];
      std::snprintf(line, sizeof line, "  %-22s %12s\n", name.c_str(), shown(value).c_str());
      out << line;
    }
  }
  cost_lines(*this, out);
  return out.str();
}

nlohmann::json TuneSummary::to_json() const {
  nlohmann::json j;
  nlohmann::json g = nlohmann::json::object();
  for (std::size_t i = 0; i < gains.size(); ++i) g[gain_names[i]] = gains[i];
  j["gains"] = g;
  j["objective_oracle"] = io::json_number(objective_oracle);
  j["objective_surrogate"] = io::json_number(objective_surrogate);
  j["feasible"] = feasible;
  j["stable"] = stable;
  j["settled"] = settled;
  nlohmann::json req = nlohmann::json::object();
  for (const auto& r : requirements) {
    req[r.metric] = {{"bound", r.upper_bound},
                     {"oracle", io::json_number(r.oracle)},
                     {"surrogate", io::json_number(r.surrogate)},
                     {"margin", io::json_number(r.margin)},
                     {"holds", r.holds}};
  }
  j["requirements"] = req;
  nlohmann::json m = nlohmann::json::object();
  for (const auto& [name, value] : metrics) m[name] = io::json_number(value);
  j["metrics"] = m;
  j["at_bound"] = at_bound;
  j["oracle_evaluations"] = oracle_evaluations;
  j["oracle_runs"] = oracle_runs;
  j["archive_hits"] = archive_hits;
  j["surrogate_evaluations"] = surrogate_evaluations;
  j["wall_time_s"] = wall_time_s;
  j["strategy"] = std::string(strategy_name(strategy));
  nlohmann::json stage_list = nlohmann::json::array();
  for (const StageReport& r : stages) {
    stage_list.push_back(
        {{"stage", std::string(stage_name(r.stage))},
         {"evaluator", std::string(evaluator_name(r.evaluator))},
         {"optimizer", r.stage == Stage::learning_loop
                           ? nlohmann::json(nullptr)
                           : nlohmann::json(std::string(optimizer_name(r.optimizer)))},
         {"evaluations", r.evaluations},
         {"termination", std::string(termination_name(r.termination))}});
  }
  j["stages"] = stage_list;
  j["termination"] = std::string(termination_name(termination));
  j["fallback"] = std::string(fallback_name(fallback));
  if (learn) {
    j["learn"] = {{"stop", std::string(learn_stop_name(learn->stop))},
                  {"model", std::string(learn_model_name(learn->model))},
                  {"initial_points", learn->initial_points},
                  {"iterations", learn->iterations},
                  {"global_steps", learn->global_steps},
                  {"local_steps", learn->local_steps},
                  {"restoring_steps", learn->restoring_steps},
                  {"last_expected_improvement", learn->last_expected_improvement},
                  {"trust_radius", learn->trust_radius}};
  }
  j["notes"] = notes;
  return j;
}

}  // namespace flextune::tune
