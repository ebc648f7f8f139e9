#include <flextune/io/atomic_file.hpp>
#include <flextune/io/csv.hpp>
#include <flextune/io/plot.hpp>
#include <flextune/sim/metric.hpp>
#include <flextune/sim/report.hpp>

#include <cmath>

namespace flextune::sim {
namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

nlohmann::json number_or_null(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

}  // namespace

nlohmann::json criteria_json(const SimulationResult& r) {
  const Criteria& c = r.criteria;
  nlohmann::json j;
  for (Metric m : all_metrics())
    j[std::string(metric_name(m))] = number_or_null(metric_value(c, m));
  j["stable"] = r.stable;
  j["settled"] = r.settled;
  j["reason"] = r.reason;
  j["t_end_s"] = r.t_end_s;
  j["peak_theta_deg"] = number_or_null(c.peak_theta_rad * kRadToDeg);
  j["rhs_evaluations"] = r.rhs_evaluations;
  j["steps"] = r.steps;
  j["wall_time_s"] = r.wall_time_s;
  return j;
}

std::string trajectories_csv(const std::vector<LabelledRun>& runs) {
  io::CsvTable table;
  table.header = {"kvc",     "t_s",           "theta_deg", "theta_dot_rad_s",
                  "delta_m", "delta_dot_m_s", "u_V",       "y_tip_m"};
  for (const LabelledRun& run : runs) {
    const Trajectory& tr = run.result.trajectory;
    for (std::size_t i = 0; i < tr.size(); ++i) {
      table.rows.push_back(
          {io::format_number(run.kvc_V_s_per_m2), io::format_number(tr.t_s[i]),
           io::format_number(tr.theta_rad[i] * kRadToDeg), io::format_number(tr.theta_dot_rad_s[i]),
           io::format_number(tr.delta_m[i]), io::format_number(tr.delta_dot_m_s[i]),
           io::format_number(tr.u_V[i]), io::format_number(tr.y_tip_m[i])});
    }
  }
  return io::format_csv(table);
}

void plot_responses(const std::vector<LabelledRun>& runs, double theta_ref_rad,
                    const std::filesystem::path& output, const std::string& title) {
  io::PlotRequest request;
  request.output = output;
  request.width_px = 1000;
  request.height_px = 1100;
  for (std::size_t k = 0; k < runs.size(); ++k) {
    io::PlotData d{"run" + std::to_string(k), {}};
    const Trajectory& tr = runs[k].result.trajectory;
    d.rows.reserve(tr.size());
    for (std::size_t i = 0; i < tr.size(); ++i) {
      d.rows.push_back(
          {tr.t_s[i], tr.theta_rad[i] * kRadToDeg, tr.y_tip_m[i], tr.delta_m[i] * 1e3});
    }
    request.data.push_back(std::move(d));
  }
  auto curves = [&](int column) {
    std::string s;
    for (std::size_t k = 0; k < runs.size(); ++k) {
      s += (k ? ", " : "") + std::string("$run") + std::to_string(k) +
           " using 1:" + std::to_string(column) + " with lines lw 2 title " +
           io::gnuplot_quote(runs[k].label);
    }
    return s;
  };
  std::string& s = request.script;
  s += "set multiplot layout 3,1 title " + io::gnuplot_quote(title) + "\n";
  s += "set grid\nset key right bottom\nset xlabel 't (s)'\n";
  s += "set ylabel 'joint angle theta (deg)'\n";
  s += "plot " + curves(2) + ", " + io::format_number(theta_ref_rad * kRadToDeg) +
       " with lines dt 2 lc 'gray' title 'theta_ref'\n";
  s += "set ylabel 'tip position L*theta + delta (m)'\n";
  s += "plot " + curves(3) + "\n";
  s += "set key right top\nset ylabel 'tip deflection delta (mm)'\n";
  s += "plot " + curves(4) + "\n";
  s += "unset multiplot\n";
  io::render_plot(request);
}

}  // namespace flextune::sim
