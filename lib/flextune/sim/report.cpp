#include <flextune/io/atomic_file.hpp>
#include <flextune/io/csv.hpp>
#include <flextune/io/json_file.hpp>
#include <flextune/io/plot.hpp>
#include <flextune/sim/metric.hpp>
#include <flextune/sim/report.hpp>
#include <flextune/util/units.hpp>

#include <algorithm>
#include <cmath>

namespace flextune::sim {
namespace {

constexpr double kRadToDeg = util::kDegPerRad;

}  // namespace

nlohmann::json criteria_json(const SimulationResult& r) {
  const Criteria& c = r.criteria;
  nlohmann::json j;
  for (Metric m : all_metrics())
    j[std::string(metric_name(m))] = io::json_number(metric_value(c, m));
  j["stable"] = r.stable;
  j["settled"] = r.settled;
  j["reason"] = r.reason;
  j["t_end_s"] = r.t_end_s;
  j["peak_theta_deg"] = io::json_number(c.peak_theta_rad * kRadToDeg);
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

namespace {

// One data block per run: t, θ (deg), tip position (m), δ (mm), u (V).
std::vector<io::PlotData> response_data(const std::vector<LabelledRun>& runs) {
  std::vector<io::PlotData> data;
  for (std::size_t k = 0; k < runs.size(); ++k) {
    io::PlotData d{"run" + std::to_string(k), {}};
    const Trajectory& tr = runs[k].result.trajectory;
    d.rows.reserve(tr.size());
    for (std::size_t i = 0; i < tr.size(); ++i) {
      d.rows.push_back(
          {tr.t_s[i], tr.theta_rad[i] * kRadToDeg, tr.y_tip_m[i], tr.delta_m[i] * 1e3, tr.u_V[i]});
    }
    data.push_back(std::move(d));
  }
  return data;
}

// "$run0 using 1:c with lines ..., $run1 ..." for column c of every run.
std::string curves(const std::vector<LabelledRun>& runs, int column) {
  std::string s;
  for (std::size_t k = 0; k < runs.size(); ++k) {
    s += (k ? ", " : "") + std::string("$run") + std::to_string(k) +
         " using 1:" + std::to_string(column) + " with lines lw 2 title " +
         io::gnuplot_quote(runs[k].label);
  }
  return s;
}

// A horizontal line at y across the panel, in the key as `title` (or not, if empty).
std::string level(double y, const std::string& style, const std::string& title) {
  return ", " + io::format_number(y) + " with lines " + style +
         (title.empty() ? std::string(" notitle") : " title " + io::gnuplot_quote(title));
}

}  // namespace

void plot_responses(const std::vector<LabelledRun>& runs, double theta_ref_rad,
                    const std::filesystem::path& output, const std::string& title) {
  io::PlotRequest request;
  request.output = output;
  request.width_px = 1000;
  request.height_px = 1100;
  request.data = response_data(runs);
  std::string& s = request.script;
  s += "set multiplot layout 3,1 title " + io::gnuplot_quote(title) + "\n";
  s += "set grid\nset key right bottom\nset xlabel 't (s)'\n";
  s += "set ylabel 'joint angle theta (deg)'\n";
  s += "plot " + curves(runs, 2) + ", " + io::format_number(theta_ref_rad * kRadToDeg) +
       " with lines dt 2 lc 'gray' title 'theta_ref'\n";
  s += "set ylabel 'tip position L*theta + delta (m)'\n";
  s += "plot " + curves(runs, 3) + "\n";
  s += "set key right top\nset ylabel 'tip deflection delta (mm)'\n";
  s += "plot " + curves(runs, 4) + "\n";
  s += "unset multiplot\n";
  io::render_plot(request);
}

void plot_responses(const std::vector<LabelledRun>& runs, double theta_ref_rad,
                    const ResponseBounds& bounds, const std::filesystem::path& output,
                    const std::string& title) {
  io::PlotRequest request;
  request.output = output;
  request.width_px = 1000;
  request.height_px = 1400;
  request.data = response_data(runs);
  const double ref_deg = theta_ref_rad * kRadToDeg;
  const std::string bound_style = "lw 2 dt 2 lc rgb '#c00000'";
  const std::string limit_style = "lw 2 dt 4 lc rgb 'black'";
  std::string& s = request.script;
  s += "set multiplot layout 4,1 title " + io::gnuplot_quote(title) + "\n";
  // An opaque key: the bounds run across the whole panel, under it.
  s += "set grid\nset key right bottom opaque\nset xlabel 't (s)'\n";

  // Joint angle: θref, the settling band, the overshoot bound, the settling-time bound; the
  // whole move, then the same near θref, where the band (a few tenths of a degree) shows.
  std::string joint = "plot " + curves(runs, 2) + level(ref_deg, "dt 2 lc 'gray'", "theta_ref");
  double half_width = 0;  // of the zoomed panel, as a fraction of θref
  if (bounds.settling_band_fraction > 0) {
    const double f = bounds.settling_band_fraction;
    half_width = 3 * f;
    const std::string band = "±" + io::format_number(100 * f) + " % settling band";
    joint += level(ref_deg * (1 + f), "lw 1.5 dt 3 lc rgb '#2060c0'", band);
    joint += level(ref_deg * (1 - f), "lw 1.5 dt 3 lc rgb '#2060c0'", "");
  }
  if (std::isfinite(bounds.overshoot_percent)) {
    half_width = std::max(half_width, 1.5 * bounds.overshoot_percent / 100);
    joint += level(ref_deg * (1 + bounds.overshoot_percent / 100), bound_style,
                   "overshoot bound " + io::format_number(bounds.overshoot_percent) + " %");
  }
  if (std::isfinite(bounds.settling_time_s)) {
    // A vertical line has no function form: an arrow across the panel, and a key entry.
    const std::string t = io::format_number(bounds.settling_time_s);
    s += "set arrow 1 from " + t + ", graph 0 to " + t + ", graph 1 nohead " + bound_style + "\n";
    joint += ", keyentry with lines " + bound_style + " title " +
             io::gnuplot_quote("settling-time bound " + t + " s");
  }
  if (half_width == 0) half_width = 0.05;
  s += "set ylabel 'joint angle theta (deg)'\n" + joint + "\n";
  const double a = ref_deg * (1 - half_width), b = ref_deg * (1 + half_width);
  s += "set yrange [" + io::format_number(std::min(a, b)) + ":" +
       io::format_number(std::max(a, b)) + "]\n";
  // The same lines as above: no second key over the curves.
  s += "unset key\nset ylabel 'joint angle near theta_ref (deg)'\n" + joint + "\n";
  s += "set autoscale y\nunset arrow 1\nset key opaque\n";

  s += "set key right top\nset ylabel 'tip deflection delta (mm)'\n";
  s += "plot " + curves(runs, 4) + "\n";

  // Command: the peak-|u| bound and the actuator limit, both signs.
  // A margin above and below: a saturated command runs along u_max, which would otherwise
  // be the panel's border.
  s += "set ylabel 'command u (V)'\nset offsets 0, 0, graph 0.05, graph 0.05\n";
  std::string command = "plot " + curves(runs, 5);
  if (std::isfinite(bounds.peak_abs_command_V)) {
    const double b = bounds.peak_abs_command_V;
    command += level(b, bound_style, "peak |u| bound " + io::format_number(b) + " V");
    command += level(-b, bound_style, "");
  }
  if (std::isfinite(bounds.u_max_V)) {
    command +=
        level(bounds.u_max_V, limit_style, "u_max " + io::format_number(bounds.u_max_V) + " V");
    command += level(-bounds.u_max_V, limit_style, "");
  }
  s += command + "\nunset multiplot\n";
  io::render_plot(request);
}

}  // namespace flextune::sim
