// RobustSummary's reports (text, JSON) and the plot of J across the set.
#include <flextune/io/json_file.hpp>
#include <flextune/io/plot.hpp>
#include <flextune/tune/robust.hpp>
#include <flextune/util/number_text.hpp>

#include <cmath>
#include <sstream>

namespace flextune::tune {

namespace {

nlohmann::json named(const std::vector<std::string>& names, const std::vector<double>& values) {
  nlohmann::json j = nlohmann::json::object();
  for (std::size_t i = 0; i < names.size() && i < values.size(); ++i) j[names[i]] = values[i];
  return j;
}

std::string shown(double v) {
  if (std::isinf(v)) return "unsettled";
  if (std::isnan(v)) return "-";
  std::ostringstream out;
  out.precision(6);
  out << v;
  return out.str();
}

std::string point_text(const std::vector<std::string>& names, const std::vector<double>& p) {
  std::string text;
  for (std::size_t i = 0; i < names.size() && i < p.size(); ++i) {
    text += (i ? ", " : "") + names[i] + " " + shown(p[i]);
  }
  return text;
}

nlohmann::json curve_json(const RobustCurve& c) {
  nlohmann::json j;
  j["parameter"] = c.parameter;
  j["nominal"] = c.nominal;
  j["values"] = c.values;
  nlohmann::json o = nlohmann::json::array(), s = nlohmann::json::array();
  for (double v : c.oracle) o.push_back(io::json_number(v));
  for (double v : c.surrogate) s.push_back(io::json_number(v));
  j["oracle"] = o;
  j["surrogate"] = s;
  return j;
}

}  // namespace

std::string RobustSummary::full_report() const {
  std::ostringstream out;
  out << tuned.full_report();
  out << "robust objective (" << robust.name() << ") over " << samples.size()
      << " points of the set: oracle " << shown(robust_objective_oracle) << ", surrogate "
      << shown(robust_objective_surrogate) << "\n";
  out << "worst point found: " << point_text(parameter_names, worst_case_parameters) << ": J "
      << shown(worst_case_objective) << "\n";
  for (std::size_t k = 0; k < rounds.size(); ++k) {
    const RobustRound& r = rounds[k];
    out << "round " << k + 1 << ": robust J " << shown(r.robust_objective_oracle)
        << ", worst point " << point_text(parameter_names, r.worst_point) << " J "
        << shown(r.worst_objective) << (r.added ? " (added to the set)" : "") << ", "
        << r.oracle_evaluations << " oracle runs so far\n";
  }
  if (has_nominal) {
    out << "nominal tuning (" << strategy_name(nominal.strategy) << "):";
    for (std::size_t i = 0; i < nominal.gains.size(); ++i) {
      out << " " << nominal.gain_names[i] << " " << shown(nominal.gains[i]);
    }
    out << "; J at the nominal point " << shown(nominal.objective_oracle) << " (robust gains "
        << shown(tuned.objective_oracle) << ": price of robustness "
        << shown(100 * price_of_robustness) << " %); robust J over the set "
        << shown(nominal_robust_objective_oracle) << " (robust gains "
        << shown(robust_objective_oracle) << "); " << nominal.oracle_evaluations
        << " oracle runs\n";
  }
  return out.str();
}

nlohmann::json RobustSummary::to_json() const {
  nlohmann::json j = tuned.to_json();
  j["robust"] = robust.name();
  j["uncertain"] = parameter_names;
  j["robust_objective_oracle"] = io::json_number(robust_objective_oracle);
  j["robust_objective_surrogate"] = io::json_number(robust_objective_surrogate);
  j["worst_case"] = {{"parameters", named(parameter_names, worst_case_parameters)},
                     {"objective", io::json_number(worst_case_objective)}};
  nlohmann::json sample_list = nlohmann::json::array();
  for (const RobustSample& s : samples) {
    sample_list.push_back({{"parameters", named(parameter_names, s.parameters)},
                           {"objective_oracle", io::json_number(s.objective_oracle)},
                           {"objective_surrogate", io::json_number(s.objective_surrogate)},
                           {"settled", s.settled},
                           {"added", s.added}});
  }
  j["samples"] = sample_list;
  nlohmann::json round_list = nlohmann::json::array();
  for (const RobustRound& r : rounds) {
    round_list.push_back({{"gains", named(tuned.gain_names, r.gains)},
                          {"robust_objective_oracle", io::json_number(r.robust_objective_oracle)},
                          {"worst_point", named(parameter_names, r.worst_point)},
                          {"worst_objective", io::json_number(r.worst_objective)},
                          {"added", r.added},
                          {"oracle_evaluations", r.oracle_evaluations}});
  }
  j["rounds"] = round_list;
  if (has_nominal) {
    j["nominal"] = {{"gains", named(nominal.gain_names, nominal.gains)},
                    {"objective_oracle", io::json_number(nominal.objective_oracle)},
                    {"robust_objective_oracle", io::json_number(nominal_robust_objective_oracle)},
                    {"price_of_robustness", io::json_number(price_of_robustness)},
                    {"oracle_evaluations", nominal.oracle_evaluations}};
  }
  j["total_oracle_evaluations"] = total_oracle_evaluations();
  j["total_archive_hits"] = total_archive_hits();
  j["total_oracle_runs"] = total_oracle_runs();
  if (!robust_curve.values.empty()) {
    j["curves"] = {{"robust", curve_json(robust_curve)}};
    if (!nominal_curve.values.empty()) j["curves"]["nominal"] = curve_json(nominal_curve);
  }
  return j;
}

void plot_robust_curves(const RobustSummary& summary, const std::string& output,
                        const std::string& title) {
  if (summary.robust_curve.values.empty()) {
    throw std::invalid_argument("no curve to plot (curve_points = 0)");
  }
  io::PlotRequest plot;
  plot.output = output;
  plot.width_px = 1000;
  plot.height_px = 650;
  const auto rows = [](const RobustCurve& c, bool oracle) {
    std::vector<std::vector<double>> r;
    for (std::size_t k = 0; k < c.values.size(); ++k) {
      const double v = oracle ? c.oracle[k] : c.surrogate[k];
      if (std::isfinite(v)) r.push_back({c.values[k], v});
    }
    return r;
  };
  const RobustCurve& rc = summary.robust_curve;
  plot.data.push_back({"robust_oracle", rows(rc, true)});
  plot.data.push_back({"robust_net", rows(rc, false)});
  plot.data.push_back({"nominal_oracle", rows(summary.nominal_curve, true)});
  plot.data.push_back({"nominal_net", rows(summary.nominal_curve, false)});
  std::vector<std::vector<double>> samples, worst;
  for (const RobustSample& s : summary.samples) {
    if (std::isfinite(s.objective_oracle)) samples.push_back({s.parameters[0], s.objective_oracle});
  }
  if (std::isfinite(summary.worst_case_objective)) {
    worst.push_back({summary.worst_case_parameters[0], summary.worst_case_objective});
  }
  plot.data.push_back({"samples", samples});
  plot.data.push_back({"worst", worst});
  std::ostringstream s;
  s << "set title " << io::gnuplot_quote(title) << " noenhanced\n"
    << "set xlabel " << io::gnuplot_quote(rc.parameter) << " noenhanced\n"
    << "set ylabel 'J (oracle solid, network dashed)'\n"
    << "set key outside bottom center horizontal\nset grid\n"
    << "set arrow from " << rc.nominal << ", graph 0 to " << rc.nominal
    << ", graph 1 nohead dt 3 lc rgb 'gray40'\n"
    << "set label 'nominal' at " << rc.nominal << ", graph 0.97 offset 0.5, 0 tc rgb 'gray40'\n";
  std::string plots = "plot $robust_oracle w l lw 2 lc rgb '#1f77b4' title 'robust gains, oracle'";
  if (!plot.data[1].rows.empty())
    plots += ", $robust_net w l lw 2 dt 2 lc rgb '#1f77b4' title 'robust gains, network'";
  if (!plot.data[2].rows.empty())
    plots += ", $nominal_oracle w l lw 2 lc rgb '#d62728' title 'nominal gains, oracle'";
  if (!plot.data[3].rows.empty())
    plots += ", $nominal_net w l lw 2 dt 2 lc rgb '#d62728' title 'nominal gains, network'";
  if (!samples.empty()) plots += ", $samples w p pt 7 ps 1.2 lc rgb '#1f77b4' title 'set samples'";
  if (!worst.empty()) plots += ", $worst w p pt 6 ps 2.5 lw 2 lc rgb 'black' title 'worst point'";
  s << plots << "\n";
  plot.script = s.str();
  io::render_plot(plot);
}

}  // namespace flextune::tune
