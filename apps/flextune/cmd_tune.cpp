// flextune tune: the Kvc that minimises the criterion for a task, verified on the oracle.
#include "cli_common.hpp"
#include "commands.hpp"

#include <flextune/io/atomic_file.hpp>
#include <flextune/io/plot.hpp>
#include <flextune/sim/report.hpp>
#include <flextune/tune/tune.hpp>

#include <cmath>
#include <cstdio>
#include <memory>

namespace flextune::cli {
namespace {

struct TuneCliOptions {
  TaskOptions task;
  PlantOptions plant;
  std::string model_path, strategy = "surrogate-then-oracle", optimizer;
  double kvc_min = 0, kvc_max = 1e6;
  int points = 40;
  std::string plot_path;
  bool json = false;
};

nlohmann::json finite_or_null(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

int run_tune(const TuneCliOptions& o) {
  io::check_outputs({{"--plot", o.plot_path}},
                    {{"--plant", o.plant.plant_file}, {"--model", o.model_path}});
  if (!o.plot_path.empty()) io::check_plot_path(o.plot_path);
  const plant::ArmParams arm = arm_params(o.plant, o.task.payload_kg);
  tune::TuneRequest request;
  request.task.theta_ref_rad = deg_to_rad(o.task.theta_ref_deg);
  request.task.payload_mass_kg = o.task.payload_kg;
  request.task.gains = {o.task.kp, o.task.kd, 0.0};
  request.arm = arm;
  request.lower = {o.kvc_min};
  request.upper = {o.kvc_max};
  request.strategy = o.strategy;
  request.optimizer = o.optimizer;
  request.sweep_points = o.points;
  request.validate();  // before the (possibly long) model build
  surrogate::Model model;
  if (o.strategy == "surrogate" || o.strategy == "surrogate-then-oracle") {
    model = load_or_build_model(o.model_path, arm);
    request.model = &model;
  }
  const tune::TuneResult r = tune::tune(request);

  if (o.json) {
    nlohmann::json j;
    j["kvc"] = r.kvc;
    j["criterion_oracle"] = finite_or_null(r.criterion_oracle);
    j["criterion_surrogate"] = finite_or_null(r.criterion_surrogate);
    j["stable"] = r.stable;
    j["found"] = r.found;
    j["oracle_evaluations"] = r.oracle_evaluations;
    j["surrogate_evaluations"] = r.surrogate_evaluations;
    j["wall_time_s"] = r.wall_time_s;
    j["strategy"] = r.strategy;
    j["optimizer"] = r.optimizer;
    j["termination"] = r.termination;
    j["notes"] = r.notes;
    print_json(j);
  } else {
    std::printf("%s", r.report().c_str());
  }
  // Plotted after the result is printed: a plot that cannot be written must not lose it.
  if (!o.plot_path.empty() && r.found) {
    const plant::ArmModel m = plant::build_arm(arm);
    sim::SimulationOptions so;
    so.theta_ref_rad = request.task.theta_ref_rad;
    so.sample_interval_s = 1e-3;
    std::vector<sim::LabelledRun> runs;
    const double too_large = std::max(4.0 * r.kvc, o.kvc_max);
    for (auto [label, kvc] :
         {std::pair<std::string, double>{"Kvc = 0", 0.0},
          {"tuned Kvc = " + std::to_string(static_cast<long>(r.kvc)), r.kvc},
          {"too large Kvc = " + std::to_string(static_cast<long>(too_large)), too_large}}) {
      runs.push_back(
          {label, kvc, sim::simulate(m, control::MpidLaw({o.task.kp, o.task.kd, kvc}), so)});
    }
    sim::plot_responses(runs, so.theta_ref_rad, o.plot_path, "tuned MPID (" + r.strategy + ")");
  }

  if (!r.found) {
    std::fprintf(stderr, "flextune: no stable gain in bounds [%g, %g]\n", o.kvc_min, o.kvc_max);
    return 3;
  }
  return 0;
}

}  // namespace

void add_tune_command(CLI::App& app) {
  auto o = std::make_shared<TuneCliOptions>();
  CLI::App* cmd = app.add_subcommand("tune", "find the Kvc that minimises the criterion");
  add_task_options(*cmd, o->task);
  add_plant_options(*cmd, o->plant);
  cmd->add_option("--model", o->model_path,
                  "surrogate model JSON (default: build and cache the default surrogate)");
  cmd->add_option("--strategy", o->strategy, "surrogate, surrogate-then-oracle, oracle or sweep")
      ->check(CLI::IsMember(tune::strategy_names()))
      ->capture_default_str();
  cmd->add_option("--optimizer", o->optimizer,
                  "direct-l, crs2, mlsl, bobyqa, cobyla, lbfgs, ceres or grid (default: measured)")
      ->check(CLI::IsMember(tune::optimizer_names()));
  cmd->add_option("--kvc-min", o->kvc_min, "lower bound on Kvc")->capture_default_str();
  cmd->add_option("--kvc-max", o->kvc_max, "upper bound on Kvc")->capture_default_str();
  cmd->add_option("--points", o->points, "grid points of the sweep strategy")
      ->capture_default_str();
  cmd->add_option("--plot", o->plot_path, "responses with Kvc = 0, tuned and too large");
  cmd->add_flag("--json", o->json, "print one JSON object");
  cmd->callback([o] {
    const int code = run_tune(*o);
    if (code != 0) throw CLI::RuntimeError(code);
  });
}

}  // namespace flextune::cli
