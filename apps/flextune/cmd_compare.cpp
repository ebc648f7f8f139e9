// flextune compare: on the flexible arm, PD, MPID with the tuned Kvc and the adaptive PID
// (output θ, tracking a smooth step to θref) side by side, with one overlaid plot.
#include "cli_common.hpp"
#include "commands.hpp"

#include <flextune/adaptive/arm_adaptive.hpp>
#include <flextune/criterion/step_metrics.hpp>
#include <flextune/io/atomic_file.hpp>
#include <flextune/io/json_file.hpp>
#include <flextune/io/plot.hpp>
#include <flextune/sim/simulator.hpp>
#include <flextune/tune/tune.hpp>

#include <cmath>
#include <cstdio>
#include <memory>

namespace flextune::cli {
namespace {

struct CompareOptions {
  TaskOptions task;
  PlantOptions plant;
  std::string model_path, plot_path, gains_path;
  double reference_time_constant_s = 0.5;
  bool json = false;
  bool allow_model_mismatch = false;
};

struct Row {
  std::string name;
  double criterion = 0;
  bool stable = false;
  criterion::StepMetrics metrics;
  std::vector<double> t, theta, delta, u;
};

Row simulate_fixed(const plant::ArmModel& m, const std::string& name,
                   const control::ControlLaw& law, double theta_ref_rad) {
  sim::SimulationOptions o;
  o.theta_ref_rad = theta_ref_rad;
  o.sample_interval_s = 1e-3;
  const sim::SimulationResult r = sim::simulate(m, law, o);
  Row row{name,
          r.criteria.criterion,
          r.stable,
          {},
          r.trajectory.t_s,
          r.trajectory.theta_rad,
          r.trajectory.delta_m,
          r.trajectory.u_V};
  row.metrics = criterion::step_metrics(row.t, row.theta, row.u, theta_ref_rad);
  return row;
}

int run_compare(const CompareOptions& o) {
  io::check_outputs({{"--plot", o.plot_path}},
                    {{"--plant", o.plant.plant_file}, {"--model", o.model_path}});
  if (!o.plot_path.empty()) io::check_plot_path(o.plot_path);
  const plant::ArmParams arm = arm_params(o.plant, o.task.payload_kg);
  const plant::ArmModel m = plant::build_arm(arm);
  const double theta_ref = deg_to_rad(o.task.theta_ref_deg);

  // MPID: Kvc tuned by the default strategy.
  const surrogate::Model model = load_or_build_model(o.model_path, arm, o.allow_model_mismatch);
  tune::TuneRequest request;
  request.task.theta_ref_rad = theta_ref;
  request.task.payload_mass_kg = o.task.payload_kg;
  request.task.gains = {o.task.kp, o.task.kd, 0.0};
  request.arm = arm;
  request.model = &model;
  request.allow_model_mismatch = o.allow_model_mismatch;  // warned about above
  const tune::TuneSummary tuned = tune::tune(request);
  if (!tuned.feasible) {
    std::fprintf(stderr, "flextune: tuning found no settled Kvc for this task\n");
    return 3;  // as tune: no settled gain
  }

  std::vector<Row> rows;
  rows.push_back(simulate_fixed(m, "PD", control::PdLaw(o.task.kp, o.task.kd), theta_ref));
  rows.push_back(
      simulate_fixed(m, "MPID (tuned Kvc " + std::to_string(static_cast<long>(tuned.kvc)) + ")",
                     control::MpidLaw({o.task.kp, o.task.kd, tuned.kvc}), theta_ref));

  adaptive::ArmAdaptiveTask task;
  task.theta_ref_rad = theta_ref;
  task.reference_time_constant_s = o.reference_time_constant_s;
  const adaptive::AdaptiveGains gains = adaptive::default_arm_gains();
  const adaptive::ArmAdaptiveResult a = adaptive::simulate_arm_adaptive(m, gains, task);
  Row arow{"adaptive PID", a.criterion_m2_s, a.stable, {}, a.t_s, a.theta_rad, a.delta_m, a.u_V};
  arow.metrics = criterion::step_metrics(arow.t, arow.theta, arow.u, theta_ref);
  rows.push_back(arow);

  if (o.json) {
    nlohmann::json j;
    j["kvc"] = tuned.kvc;
    j["controllers"] = nlohmann::json::array();
    for (const Row& r : rows) {
      j["controllers"].push_back({{"name", r.name},
                                  {"criterion", io::json_number(r.criterion)},
                                  {"stable", r.stable},
                                  {"settling_time_s", r.metrics.settling_time_s},
                                  {"overshoot_percent", r.metrics.overshoot_percent},
                                  {"peak_abs_command_V", r.metrics.peak_abs_command_V},
                                  {"final_error_deg", rad_to_deg(r.metrics.final_error_rad)}});
    }
    print_json(j);
  } else {
    std::printf("%-26s %12s %10s %11s %12s %14s\n", "controller", "criterion", "settling",
                "overshoot", "peak |u|", "final error");
    for (const Row& r : rows) {
      std::printf("%-26s %12.5g %8.3f s %9.2f %% %10.1f V %11.2e deg%s\n", r.name.c_str(),
                  r.criterion, r.metrics.settling_time_s, r.metrics.overshoot_percent,
                  r.metrics.peak_abs_command_V, rad_to_deg(r.metrics.final_error_rad),
                  r.stable ? "" : "  UNSTABLE");
    }
  }
  // Plotted after the table is printed: a plot that cannot be written must not lose it.
  if (!o.plot_path.empty()) {
    io::PlotRequest p;
    p.output = o.plot_path;
    p.width_px = 1000;
    p.height_px = 1100;
    for (std::size_t k = 0; k < rows.size(); ++k) {
      io::PlotData d{"r" + std::to_string(k), {}};
      for (std::size_t i = 0; i < rows[k].t.size(); ++i) {
        d.rows.push_back(
            {rows[k].t[i], rad_to_deg(rows[k].theta[i]), rows[k].delta[i] * 1e3, rows[k].u[i]});
      }
      p.data.push_back(std::move(d));
    }
    auto curves = [&](int column) {
      std::string s;
      for (std::size_t k = 0; k < rows.size(); ++k) {
        s += (k ? ", " : "") + std::string("$r") + std::to_string(k) +
             " using 1:" + std::to_string(column) + " with lines lw 2 title " +
             io::gnuplot_quote(rows[k].name);
      }
      return s;
    };
    char title[160];
    std::snprintf(title, sizeof title,
                  "PD vs tuned MPID vs adaptive PID: theta_ref %g deg, Mt %g kg",
                  o.task.theta_ref_deg, o.task.payload_kg);
    p.script = "set multiplot layout 3,1 title " + io::gnuplot_quote(title) +
               "\nset grid\nset xlabel 't (s)'\nset key right bottom\n"
               "set ylabel 'joint angle (deg)'\nplot " +
               curves(2) + "\nset key right top\nset ylabel 'tip deflection (mm)'\nplot " +
               curves(3) + "\nset ylabel 'command u (V)'\nplot " + curves(4) +
               "\nunset multiplot\n";
    io::render_plot(p);
  }
  int code = 0;
  for (const Row& r : rows) {
    if (!r.stable) {
      std::fprintf(stderr, "flextune: %s is unstable\n", r.name.c_str());
      code = 3;
    }
  }
  return code;
}

}  // namespace

void add_compare_command(CLI::App& app) {
  auto o = std::make_shared<CompareOptions>();
  CLI::App* cmd =
      app.add_subcommand("compare", "PD, tuned MPID and adaptive PID on the arm, side by side");
  add_task_options(*cmd, o->task);
  add_plant_options(*cmd, o->plant);
  cmd->add_option("--model", o->model_path,
                  "surrogate model JSON file (default: the default surrogate)");
  add_allow_model_mismatch_flag(*cmd, o->allow_model_mismatch);
  cmd->add_option("--reference-tau", o->reference_time_constant_s,
                  "adaptive PID: time constant of the smooth step it tracks (s)")
      ->check(positive_number())
      ->capture_default_str();
  cmd->add_option("--plot", o->plot_path, "overlaid responses (.png or .svg)");
  cmd->add_flag("--json", o->json, "print one JSON object");
  cmd->callback([o] {
    const int code = run_compare(*o);
    if (code != 0) throw CLI::RuntimeError(code);
  });
}

}  // namespace flextune::cli
