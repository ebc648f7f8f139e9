// flextune simulate: one closed-loop run of the arm (or several, overlaid, with a Kvc list).
#include "cli_common.hpp"
#include "commands.hpp"

#include <flextune/control/law.hpp>
#include <flextune/io/atomic_file.hpp>
#include <flextune/io/plot.hpp>
#include <flextune/plant/arm.hpp>
#include <flextune/sim/report.hpp>
#include <flextune/sim/simulator.hpp>

#include <cstdio>
#include <memory>
#include <optional>
#include <sstream>

namespace flextune::cli {
namespace {

struct SimulateOptions {
  TaskOptions task;
  PlantOptions plant;
  std::string kvc_list = "0";
  std::string law = "mpid";
  double relay_epsilon = 1e-3;
  double t_final_s = 10.0;
  double u_max_V = 0.0;
  std::string integrator = "dop853";
  std::optional<double> rtol;  ///< empty: the simulator's default
  std::string csv_path, plot_path;
  bool json = false;
};

std::string kvc_label(double kvc) {
  std::ostringstream out;
  out << "Kvc = " << kvc;
  return out.str();
}

int run_simulate(const SimulateOptions& o) {
  const std::vector<double> kvcs = parse_number_list(o.kvc_list, "--kvc");
  // The tuner's caps (tune.hpp says what a run costs beyond them).
  for (double kvc : kvcs) check_gain_cap("--kvc", "kvc", kvc);
  check_gain_cap("--kp", "kp", o.task.kp);
  check_gain_cap("--kd", "kd", o.task.kd);
  io::check_outputs({{"--csv", o.csv_path}, {"--plot", o.plot_path}},
                    {{"--plant", o.plant.plant_file}});
  if (!o.plot_path.empty()) io::check_plot_path(o.plot_path);
  const plant::ArmModel model = plant::build_arm(arm_params(o.plant, o.task.payload_kg));

  sim::SimulationOptions options;
  options.theta_ref_rad = deg_to_rad(o.task.theta_ref_deg);
  options.t_final_s = o.t_final_s;
  options.time_domain_metrics = true;
  if (o.u_max_V > 0) options.max_abs_command_V = o.u_max_V;  // 0: none (checked >= 0)
  options.integrator = sim::IntegratorSettings::defaults_for(ode::parse_method(o.integrator));
  if (o.rtol) {
    // A user's rtol keeps the default ratio of absolute to relative tolerance.
    const double ratio =
        options.integrator.absolute_tolerance / options.integrator.relative_tolerance;
    options.integrator.relative_tolerance = *o.rtol;
    options.integrator.absolute_tolerance = *o.rtol * ratio;
  }
  if (!o.csv_path.empty() || !o.plot_path.empty()) options.sample_interval_s = 1e-3;

  std::vector<sim::LabelledRun> runs;
  for (double kvc : kvcs) {
    const auto law = control::make_law(o.law, {o.task.kp, o.task.kd, kvc}, o.relay_epsilon);
    runs.push_back({kvc_label(kvc), kvc, sim::simulate(model, *law, options)});
  }

  if (!o.csv_path.empty()) io::write_file_atomically(o.csv_path, sim::trajectories_csv(runs));
  if (!o.plot_path.empty()) {
    std::ostringstream title;
    title << o.law << ": theta_ref " << o.task.theta_ref_deg << " deg, Mt " << o.task.payload_kg
          << " kg, Kp " << o.task.kp << ", Kd " << o.task.kd;
    sim::plot_responses(runs, options.theta_ref_rad, o.plot_path, title.str());
  }

  const auto exact = plant::exact_clamped_tip_mass_frequencies(model.params, model.modes());
  const std::vector<double> modal(model.clamped_hub_frequencies_rad_s.data(),
                                  model.clamped_hub_frequencies_rad_s.data() + model.modes());
  bool all_stable = true;
  for (const auto& run : runs) all_stable = all_stable && run.result.stable;

  if (o.json) {
    auto record = [&](const sim::LabelledRun& run) {
      nlohmann::json j = sim::criteria_json(run.result);
      j["kvc"] = run.kvc_V_s_per_m2;
      return j;
    };
    nlohmann::json out = runs.size() == 1 ? record(runs[0]) : nlohmann::json::object();
    if (runs.size() > 1) {
      out["runs"] = nlohmann::json::array();
      for (const auto& run : runs) out["runs"].push_back(record(run));
    }
    out["law"] = o.law;
    out["theta_ref_deg"] = o.task.theta_ref_deg;
    out["payload_kg"] = o.task.payload_kg;
    out["kp"] = o.task.kp;
    out["kd"] = o.task.kd;
    out["modes"] = model.modes();
    out["modal_frequencies_rad_s"] = modal;
    out["exact_frequencies_rad_s"] = exact;
    out["integrator"] = ode::method_name(options.integrator.method);
    print_json(out);
  } else {
    std::printf("law %s, theta_ref %g deg, Mt %g kg, Kp %g, Kd %g, N = %d modes\n", o.law.c_str(),
                o.task.theta_ref_deg, o.task.payload_kg, o.task.kp, o.task.kd, model.modes());
    std::printf("clamped-hub frequencies (rad/s):");
    for (double w : modal) std::printf(" %.4f", w);
    std::printf("   exact (tip mass):");
    for (double w : exact) std::printf(" %.4f", w);
    std::printf("\n");
    for (const auto& run : runs) {
      const auto& c = run.result.criteria;
      // A stable run whose joint never stays in the 2 % band (DESIGN §9) is said so: its
      // criterion can be small while the arm is far from the target.
      const char* state = !run.result.stable   ? "UNSTABLE"
                          : run.result.settled ? "stable, settled"
                                               : "stable, NOT SETTLED";
      std::printf(
          "%-14s criterion %-12.6g %s  settling %.3f s  overshoot %.2f %%  rise %.3f s"
          "  peak |u| %.1f V  final error %.3g deg  (%ld RHS evaluations, %.2f ms)\n",
          run.label.c_str(), c.criterion, state, c.settling_time_s, c.overshoot_percent,
          c.rise_time_s, c.peak_abs_command_V, rad_to_deg(c.final_error_rad),
          run.result.rhs_evaluations, run.result.wall_time_s * 1e3);
      if (!run.result.stable) std::printf("               %s\n", run.result.reason.c_str());
    }
  }
  if (!all_stable) {
    for (const auto& run : runs) {
      if (!run.result.stable) {
        std::fprintf(stderr, "flextune: %s is unstable: %s\n", run.label.c_str(),
                     run.result.reason.c_str());
      }
    }
    return 3;
  }
  return 0;
}

}  // namespace

void add_simulate_command(CLI::App& app) {
  auto options = std::make_shared<SimulateOptions>();
  CLI::App* cmd = app.add_subcommand("simulate", "simulate the closed loop on the step task");
  add_task_options(*cmd, options->task);
  add_plant_options(*cmd, options->plant);
  cmd->add_option("--kvc", options->kvc_list,
                  "vibration gain Kvc (V s/m^2), or a comma-separated list to overlay")
      ->capture_default_str();
  cmd->add_option("--law", options->law, "control law: mpid, pd or mpid-relay")
      ->check(CLI::IsMember(control::law_names()))
      ->capture_default_str();
  CLI::Option* relay_epsilon = cmd->add_option("--relay-epsilon", options->relay_epsilon,
                                               "mpid-relay: sgn smoothing (rad/s); 0 = exact sign")
                                   ->check(non_negative_number())
                                   ->capture_default_str();
  cmd->add_option("--t-final", options->t_final_s, "simulated time ts (s)")
      ->check(horizon_s(kMaxArmHorizon_s))
      ->capture_default_str();
  cmd->add_option("--u-max", options->u_max_V, "actuator saturation |u| <= u_max (V); 0: none")
      ->check(non_negative_number());
  cmd->add_option("--integrator", options->integrator,
                  "dop853 (default: the fast path for pd and mpid; other laws run arkode-erk), "
                  "arkode-erk, cvode-adams or cvode-bdf")
      ->capture_default_str();
  cmd->add_option_function<double>(
         "--rtol", [options](const double& rtol) { options->rtol = rtol; },
         "relative tolerance (default 1e-5 for dop853, 1e-8 for the SUNDIALS methods)")
      ->check(positive_number());
  cmd->add_option("--csv", options->csv_path, "write the trajectories (1 ms samples) to CSV");
  cmd->add_option("--plot", options->plot_path, "plot the responses (.png or .svg)");
  cmd->add_flag("--json", options->json, "print one JSON object on stdout");
  cmd->callback([options, relay_epsilon] {
    if (relay_epsilon->count() > 0 && options->law != "mpid-relay") {
      throw std::invalid_argument("--relay-epsilon applies to --law mpid-relay only");
    }
    const int code = run_simulate(*options);
    if (code != 0) throw CLI::RuntimeError(code);
  });
}

}  // namespace flextune::cli
