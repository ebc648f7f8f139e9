// TuneSummary's reports: brief and full text for people, JSON for programs (DESIGN §8).
#include <flextune/tune/tune.hpp>

#include <cmath>
#include <cstdio>
#include <sstream>

namespace flextune::tune {

namespace {

nlohmann::json number_or_null(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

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
      << ", " << s.optimizer << ")\n";
  out << "termination: " << s.termination << "\n";
  for (const auto& n : s.notes) out << "note: " << n << "\n";
}

}  // namespace

std::string TuneSummary::brief_report() const {
  std::ostringstream out;
  if (!settled) out << "no settled gain in bounds; the best point seen:\n";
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
  j["objective_oracle"] = number_or_null(objective_oracle);
  j["objective_surrogate"] = number_or_null(objective_surrogate);
  j["feasible"] = feasible;
  j["stable"] = stable;
  j["settled"] = settled;
  nlohmann::json req = nlohmann::json::object();
  for (const auto& r : requirements) {
    req[r.metric] = {{"bound", r.upper_bound},
                     {"oracle", number_or_null(r.oracle)},
                     {"surrogate", number_or_null(r.surrogate)},
                     {"margin", number_or_null(r.margin)},
                     {"holds", r.holds}};
  }
  j["requirements"] = req;
  nlohmann::json m = nlohmann::json::object();
  for (const auto& [name, value] : metrics) m[name] = number_or_null(value);
  j["metrics"] = m;
  j["at_bound"] = at_bound;
  j["oracle_evaluations"] = oracle_evaluations;
  j["surrogate_evaluations"] = surrogate_evaluations;
  j["wall_time_s"] = wall_time_s;
  j["strategy"] = std::string(strategy_name(strategy));
  j["optimizer"] = optimizer;
  j["termination"] = termination;
  j["notes"] = notes;
  return j;
}

}  // namespace flextune::tune
