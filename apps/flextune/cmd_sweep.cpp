// flextune sweep: the chapter's Fig. 16, criterion against Kvc from the simulator and the
// network, with both wall times and their ratio.
#include "cli_common.hpp"
#include "commands.hpp"

#include <flextune/io/atomic_file.hpp>
#include <flextune/io/json_file.hpp>
#include <flextune/io/plot.hpp>
#include <flextune/tune/archived_objective.hpp>
#include <flextune/tune/objective.hpp>
#include <flextune/util/number_text.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>

namespace flextune::cli {
namespace {

struct SweepOptions {
  TaskOptions task;
  PlantOptions plant;
  std::string model_path, plot_path;
  int points = 40;
  double kvc_min = 0, kvc_max = 1e6;
  bool json = false;
  bool allow_model_mismatch = false;
  std::string integrator = "dop853";
  ArchiveCliOptions archive;
};

int run_sweep(const SweepOptions& o) {
  if (!(o.kvc_min < o.kvc_max) || !std::isfinite(o.kvc_min) || !std::isfinite(o.kvc_max)) {
    throw std::invalid_argument("--kvc-min must be below --kvc-max, both finite");
  }
  io::check_outputs({{"--plot", o.plot_path}}, {{"--plant", o.plant.plant_file},
                                                {"--model", o.model_path},
                                                archive_input(o.archive),
                                                archive_lock_input(o.archive)});
  if (!o.plot_path.empty()) io::check_plot_path(o.plot_path);
  const plant::ArmParams arm = arm_params(o.plant, o.task.payload_kg);
  tune::Task task;
  task.theta_ref_rad = deg_to_rad(o.task.theta_ref_deg);
  task.payload_mass_kg = o.task.payload_kg;
  task.gains = {o.task.kp, o.task.kd, 0.0};
  const surrogate::Model model = load_or_build_model(o.model_path, arm, o.allow_model_mismatch);
  // The range itself, named as the user gave it (the grid's first point outside would
  // be refused too, but by a value the user never typed).
  for (std::size_t k = 0; k < model.input_count(); ++k) {
    if (model.input_names()[k] != "kvc") continue;
    const double lo = model.input_lower()[k], hi = model.input_upper()[k];
    for (const auto& [option, value] :
         {std::pair{"--kvc-min", o.kvc_min}, {"--kvc-max", o.kvc_max}}) {
      if (value < lo || value > hi) {
        throw std::invalid_argument(std::string(option) + " " + util::number_text(value) +
                                    " is outside the model's Kvc domain [" + util::number_text(lo) +
                                    ", " + util::number_text(hi) + "]");
      }
    }
  }
  const tune::SurrogateObjective network(model, task, {"kvc"});
  sim::SimulationOptions simulation;
  simulation.integrator = sim::IntegratorSettings::defaults_for(ode::parse_method(o.integrator));
  const tune::OracleObjective oracle(arm, task, {"kvc"}, "mpid", simulation);

  std::vector<double> grid(o.points), c_oracle(o.points), c_network(o.points);
  for (int i = 0; i < o.points; ++i) {
    // Capped at kvc_max: rounding must not step past a --kvc-max on the domain's edge.
    grid[i] = std::min(o.kvc_max, o.kvc_min + (o.kvc_max - o.kvc_min) * i / (o.points - 1));
  }
  // The network first: it refuses a Kvc outside its domain (naming it) before the
  // simulator has spent any time.
  using clock = std::chrono::steady_clock;
  auto t0 = clock::now();
  for (int i = 0; i < o.points; ++i) c_network[i] = network.evaluate(&grid[i]).objective;
  const double network_s = std::chrono::duration<double>(clock::now() - t0).count();
  t0 = clock::now();
  // The whole grid at once: the batch oracle's lanes, on every core.
  std::vector<std::vector<double>> points;
  for (double k : grid) points.push_back({k});
  // Through the archive when there is one: only the grid points it lacks are simulated.
  const auto archive = open_archive(o.archive);
  std::optional<tune::ArchivedObjective> archived;
  if (archive) archived.emplace(oracle, *archive);
  const std::vector<tune::Evaluation> runs =
      archived ? archived->evaluate_all(points) : oracle.evaluate_all(points);
  const long hits = archived ? archived->archive_hits() : 0;
  for (int i = 0; i < o.points; ++i) c_oracle[i] = runs[i].objective;
  const double oracle_s = std::chrono::duration<double>(clock::now() - t0).count();

  if (!o.plot_path.empty()) {
    io::PlotRequest p;
    p.output = o.plot_path;
    p.width_px = 900;
    p.height_px = 600;
    io::PlotData d{"sweep", {}};
    for (int i = 0; i < o.points; ++i) {
      d.rows.push_back({grid[i], std::isfinite(c_oracle[i]) ? c_oracle[i] : NAN, c_network[i]});
    }
    p.data.push_back(d);
    p.script =
        "set logscale y\nset grid\nset xlabel 'Kvc (V s/m^2)'\nset ylabel 'criterion (m^2 s)'\n"
        "set title 'criterion against Kvc (oracle " +
        std::to_string(oracle_s) + " s, network " + std::to_string(network_s) +
        " s)'\n"
        "plot $sweep using 1:2 with linespoints lw 2 title 'simulator', "
        "$sweep using 1:3 with lines lw 2 dt 2 title 'network'\n";
    io::render_plot(p);
  }
  // A grid read (partly) from the archive did not time the simulator: no speed-up then.
  const double speedup = hits > 0 ? NAN : network_s > 0 ? oracle_s / network_s : INFINITY;
  if (o.json) {
    nlohmann::json j;
    j["kvc_grid"] = grid;
    nlohmann::json co = nlohmann::json::array();
    for (double c : c_oracle) co.push_back(io::json_number(c));
    j["criterion_oracle"] = co;
    j["criterion_surrogate"] = c_network;
    j["oracle_wall_time_s"] = oracle_s;
    j["surrogate_wall_time_s"] = network_s;
    j["speedup"] = io::json_number(speedup);
    j["oracle_runs"] = archived ? archived->oracle_runs() : static_cast<long>(points.size());
    j["archive_hits"] = hits;
    print_json(j);
  } else {
    std::printf("%14s %14s %14s\n", "Kvc", "C simulator", "C network");
    for (int i = 0; i < o.points; ++i)
      std::printf("%14g %14.6g %14.6g\n", grid[i], c_oracle[i], c_network[i]);
    if (hits > 0) {
      std::printf("simulator %.4f s (%ld of %zu points read from the archive), network %.6f s\n",
                  oracle_s, hits, points.size(), network_s);
    } else {
      std::printf("simulator %.4f s, network %.6f s: %.0fx faster\n", oracle_s, network_s, speedup);
    }
  }
  return 0;
}

}  // namespace

void add_sweep_command(CLI::App& app) {
  auto o = std::make_shared<SweepOptions>();
  CLI::App* cmd = app.add_subcommand("sweep", "criterion against Kvc: simulator and network");
  add_task_options(*cmd, o->task);
  add_plant_options(*cmd, o->plant);
  cmd->add_option("--model", o->model_path,
                  "surrogate model JSON file (default: the default surrogate)");
  add_allow_model_mismatch_flag(*cmd, o->allow_model_mismatch);
  cmd->add_option("--points", o->points, "grid points")
      ->check(integer_in(2, kMaxGridPoints))
      ->capture_default_str();
  cmd->add_option("--kvc-min", o->kvc_min, "lower end")
      ->check(finite_number())
      ->capture_default_str();
  cmd->add_option("--kvc-max", o->kvc_max, "upper end")
      ->check(finite_number())
      ->capture_default_str();
  cmd->add_option("--integrator", o->integrator,
                  "the oracle's: dop853 (default; the grid in the batch oracle's lanes), "
                  "arkode-erk, cvode-adams or cvode-bdf (one run at a time)")
      ->check(CLI::IsMember({"dop853", "arkode-erk", "cvode-adams", "cvode-bdf"}))
      ->capture_default_str();
  cmd->add_option("--plot", o->plot_path, "plot (chapter Fig. 16), .png or .svg");
  cmd->add_flag("--json", o->json, "print one JSON object");
  add_archive_options(*cmd, o->archive);
  cmd->callback([o] { run_sweep(*o); });
}

}  // namespace flextune::cli
