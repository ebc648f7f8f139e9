// flextune tune: the Kvc that minimises the criterion for a task, verified on the oracle;
// with --study, the problem of a study file (any gains, requirements; cmd_study.cpp runs it).
#include "cli_common.hpp"
#include "commands.hpp"

#include <flextune/io/atomic_file.hpp>
#include <flextune/io/plot.hpp>
#include <flextune/sim/report.hpp>
#include <flextune/tune/tune.hpp>
#include <flextune/util/number_text.hpp>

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
  int oracle_budget = tune::TuneRequest{}.oracle_budget;
  int refine_budget = tune::TuneRequest{}.refine_budget;
  int learn_batch = tune::TuneRequest{}.learn_batch;
  unsigned long long learn_seed = tune::TuneRequest{}.learn_seed;
  std::string learn_model{tune::learn_model_name(tune::TuneRequest{}.learn_model)};
  std::string plot_path;
  bool json = false;
  bool allow_model_mismatch = false;
  std::string study_path;
  ArchiveCliOptions archive;
};

// The one-gain options and the study key that takes their place: with --study, the file
// is the whole problem, and an option beside it would be a second answer to one question.
struct StudyKeyOfOption {
  const char* option;
  const char* key;
};
constexpr StudyKeyOfOption kStudyKeyOfOption[] = {
    {"--theta-ref-deg", "task.theta_ref_deg"},
    {"--payload-kg", "task.payload_kg"},
    {"--kp", "gains.kp"},
    {"--kd", "gains.kd"},
    {"--kvc-min", "gains.kvc"},
    {"--kvc-max", "gains.kvc"},
    {"--plant", "plant"},
    {"--modes", "modes"},
    {"--strategy", "strategy"},
    {"--optimizer", "optimizer"},
    {"--points", "sweep_points"},
    {"--oracle-budget", "oracle_budget"},
    {"--refine-budget", "refine_budget"},
    {"--learn-batch", "learn_batch"},
    {"--learn-seed", "learn_seed"},
    {"--learn-model", "learn_model"},
};

int run_tune(const TuneCliOptions& o) {
  io::check_outputs({{"--plot", o.plot_path}}, {{"--plant", o.plant.plant_file},
                                                {"--model", o.model_path},
                                                archive_input(o.archive),
                                                archive_lock_input(o.archive)});
  if (!o.plot_path.empty()) io::check_plot_path(o.plot_path);
  const plant::ArmParams arm = arm_params(o.plant, o.task.payload_kg);
  tune::TuneRequest request;
  const double theta_deg = std::fabs(o.task.theta_ref_deg);
  if (!(theta_deg >= tune::kMinAbsThetaRef_deg && theta_deg <= tune::kMaxAbsThetaRef_deg)) {
    throw std::invalid_argument("--theta-ref-deg " + util::number_text(o.task.theta_ref_deg) +
                                ": |value| must be in [" +
                                util::number_text(tune::kMinAbsThetaRef_deg) + ", " +
                                util::number_text(tune::kMaxAbsThetaRef_deg) + "]");
  }
  request.task.theta_ref_rad = deg_to_rad(o.task.theta_ref_deg);
  request.task.payload_mass_kg = o.task.payload_kg;
  request.task.gains = {o.task.kp, o.task.kd, 0.0};
  request.arm = arm;
  // The bounds named as the user gave them (the request's own check names the field).
  if (!(o.kvc_min < o.kvc_max)) {
    throw std::invalid_argument("--kvc-min " + util::number_text(o.kvc_min) +
                                " must be below --kvc-max " + util::number_text(o.kvc_max));
  }
  check_gain_cap("--kvc-min", "kvc", o.kvc_min);
  check_gain_cap("--kvc-max", "kvc", o.kvc_max);
  request.lower = {o.kvc_min};
  request.upper = {o.kvc_max};
  request.strategy = tune::parse_strategy(o.strategy);
  if (!o.optimizer.empty()) request.optimizer = tune::parse_optimizer(o.optimizer);
  request.sweep_points = o.points;
  request.oracle_budget = o.oracle_budget;
  request.refine_budget = o.refine_budget;
  request.learn_batch = o.learn_batch;
  request.learn_seed = o.learn_seed;
  request.learn_model = tune::learn_model_from_name(o.learn_model);
  // Named as the user gave it (the request's own check names the field).
  if (request.strategy == tune::Strategy::learn) {
    if (const std::string problem = tune::learn_budget_problem(o.oracle_budget); !problem.empty()) {
      throw std::invalid_argument("--oracle-budget " + std::to_string(o.oracle_budget) + ": " +
                                  problem);
    }
  }
  request.allow_model_mismatch = o.allow_model_mismatch;
  request.validate();  // before the (possibly long) model build
  surrogate::Model model;
  if (tune::uses_surrogate(request.strategy)) {
    model = load_or_build_model(o.model_path, arm, o.allow_model_mismatch);
    request.model = &model;
  }
  const auto archive = open_archive(o.archive);
  request.archive = archive.get();
  const tune::TuneSummary r = [&] {
    const LearnProgressLine progress(request);
    return tune::tune(request);
  }();

  if (o.json) {
    nlohmann::json j = r.to_json();
    j["kvc"] = r.kvc;
    print_json(j);
  } else {
    std::printf("%s", r.brief_report().c_str());
  }
  // Plotted after the result is printed: a plot that cannot be written must not lose it.
  if (!o.plot_path.empty() && r.feasible) {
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
    sim::plot_responses(runs, so.theta_ref_rad, o.plot_path,
                        "tuned MPID (" + std::string(tune::strategy_name(r.strategy)) + ")");
  }

  if (!r.feasible) {
    std::fprintf(stderr, "flextune: no settled gain found in bounds [%g, %g]\n", o.kvc_min,
                 o.kvc_max);
    return 3;
  }
  return 0;
}

}  // namespace

void add_tune_command(CLI::App& app) {
  auto o = std::make_shared<TuneCliOptions>();
  CLI::App* cmd = app.add_subcommand(
      "tune",
      "find the Kvc that minimises the criterion (with --study: the study's gains, objective "
      "and requirements)");
  add_task_options(*cmd, o->task);
  add_plant_options(*cmd, o->plant);
  CLI::Option* model =
      cmd->add_option("--model", o->model_path,
                      "surrogate model JSON file (default: build and cache the default surrogate)");
  add_allow_model_mismatch_flag(*cmd, o->allow_model_mismatch);
  cmd->add_option("--strategy", o->strategy,
                  "surrogate, surrogate-then-oracle, oracle, sweep or learn (the learning loop: "
                  "no surrogate beforehand)")
      ->check(CLI::IsMember(tune::strategy_names()))
      ->capture_default_str();
  cmd->add_option("--optimizer", o->optimizer,
                  "the search's method (default: measured; docs/tuning.md compares them)")
      ->check(CLI::IsMember(tune::optimizer_names()));
  cmd->add_option("--kvc-min", o->kvc_min, "lower bound on Kvc")
      ->check(finite_number())
      ->capture_default_str();
  cmd->add_option("--kvc-max", o->kvc_max, "upper bound on Kvc")
      ->check(finite_number())
      ->capture_default_str();
  CLI::Option* points = cmd->add_option("--points", o->points,
                                        "grid points of the sweep strategy and of --optimizer grid")
                            ->check(integer_in(2, kMaxGridPoints))
                            ->capture_default_str();
  CLI::Option* optimizer = cmd->get_option("--optimizer");
  CLI::Option* oracle_budget =
      cmd->add_option("--oracle-budget", o->oracle_budget,
                      "oracle evaluations of the oracle strategy (and of the fallback to it), the "
                      "cap of the learn strategy's (2..400); default: automatic (16; learn: 30; "
                      "a study file's oracle_budget: 40 a gain with several gains or "
                      "requirements)")
          ->check(integer_in(1, tune::kMaxOracleBudget));
  CLI::Option* refine_budget =
      cmd->add_option("--refine-budget", o->refine_budget,
                      "oracle evaluations of the surrogate-then-oracle refinement; default: "
                      "automatic (6 for one gain)")
          ->check(integer_in(1, tune::kMaxOracleBudget));
  CLI::Option* learn_batch =
      cmd->add_option("--learn-batch", o->learn_batch,
                      "the learn strategy's points per iteration, run together")
          ->check(integer_in(1, 64))
          ->capture_default_str();
  CLI::Option* learn_seed =
      cmd->add_option("--learn-seed", o->learn_seed,
                      "the learn strategy's seed (initial design and committee)")
          ->check(integer_in(0, 2147483647))  // the study file's learn_seed range
          ->capture_default_str();
  CLI::Option* learn_model =
      cmd->add_option("--learn-model", o->learn_model,
                      "the learn strategy's model of the runs: committee (anchored networks) or "
                      "kriging (a Gaussian process); docs/tuning.md compares them")
          ->check(CLI::IsMember(tune::learn_model_names()))
          ->capture_default_str();
  cmd->add_option("--plot", o->plot_path,
                  "responses with Kvc = 0, tuned and too large; with --study, tuned and untuned "
                  "with the requirement bounds");
  cmd->add_flag("--json", o->json, "print one JSON object");
  add_archive_options(*cmd, o->archive);
  CLI::Option* study = cmd->add_option(
      "--study", o->study_path,
      "a study file (JSON: gains, objective, requirements, ...; flextune study --template)");
  cmd->callback([o, cmd, study, points, optimizer, model, oracle_budget, refine_budget, learn_batch,
                 learn_seed, learn_model] {
    if (study->count() > 0) {
      for (const StudyKeyOfOption& k : kStudyKeyOfOption) {
        if (cmd->get_option(k.option)->count() > 0) {
          throw std::invalid_argument(std::string(k.option) +
                                      ": not with --study (the study file gives it, as '" + k.key +
                                      "')");
        }
      }
      const int code = run_tune_study({o->study_path, o->model_path, o->plot_path, o->json,
                                       o->allow_model_mismatch, o->archive});
      if (code != 0) throw CLI::RuntimeError(code);
      return;
    }
    for (const CLI::Option* option : {learn_batch, learn_seed, learn_model}) {
      if (option->count() > 0 && o->strategy != "learn") {
        throw std::invalid_argument(option->get_name() +
                                    " applies to --strategy learn only (the strategy is '" +
                                    o->strategy + "')");
      }
    }
    if (o->strategy == "learn" && optimizer->count() > 0) {
      throw std::invalid_argument("--optimizer " + o->optimizer +
                                  ": the learn strategy chooses its points itself");
    }
    if (model->count() > 0 &&
        (o->strategy == "oracle" || o->strategy == "sweep" || o->strategy == "learn")) {
      throw std::invalid_argument("--model: the " + o->strategy +
                                  " strategy uses the simulator only, no model");
    }
    if (o->allow_model_mismatch &&
        (o->strategy == "oracle" || o->strategy == "sweep" || o->strategy == "learn")) {
      throw std::invalid_argument("--allow-model-mismatch: the " + o->strategy +
                                  " strategy uses the simulator only, no model");
    }
    // An option without effect in the chosen mode is refused, not ignored.
    if (o->strategy == "sweep" && optimizer->count() > 0) {
      throw std::invalid_argument("--optimizer " + o->optimizer +
                                  ": the sweep strategy evaluates a grid of --points on the "
                                  "oracle and uses no optimizer");
    }
    if (points->count() > 0 && o->strategy != "sweep" && o->optimizer != "grid") {
      throw std::invalid_argument("--points applies to --strategy sweep and --optimizer grid only");
    }
    if (oracle_budget->count() > 0 && (o->strategy == "surrogate" || o->strategy == "sweep")) {
      throw std::invalid_argument(
          "--oracle-budget applies to --strategy oracle and "
          "surrogate-then-oracle (its fallback) only");
    }
    if (refine_budget->count() > 0 && o->strategy != "surrogate-then-oracle") {
      throw std::invalid_argument(
          "--refine-budget applies to --strategy surrogate-then-oracle only");
    }
    const int code = run_tune(*o);
    if (code != 0) throw CLI::RuntimeError(code);
  });
}

}  // namespace flextune::cli
