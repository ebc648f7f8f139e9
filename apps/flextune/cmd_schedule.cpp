// flextune schedule: a study's gains tuned and verified over a grid of tasks (θref × Mt),
// written as JSON and CSV with a heat map; --evaluate interpolates a written schedule.
#include "cli_common.hpp"
#include "commands.hpp"

#include <flextune/io/atomic_file.hpp>
#include <flextune/io/plot.hpp>
#include <flextune/surrogate/model.hpp>
#include <flextune/tune/default_surrogate.hpp>
#include <flextune/tune/schedule.hpp>
#include <flextune/tune/study.hpp>
#include <flextune/util/number_text.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>

namespace flextune::cli {
namespace {

struct ScheduleCliOptions {
  std::string study_path, out_path, csv_path, plot_path, model_path, evaluate_path;
  std::vector<std::string> grid;
  unsigned threads = 0;
  double theta_ref_deg = 0, payload_kg = 0;
  bool json = false;
  bool allow_model_mismatch = false;
  ArchiveCliOptions archive;
};

int run_build(const ScheduleCliOptions& o) {
  io::check_outputs({{"--out", o.out_path}, {"--csv", o.csv_path}, {"--plot", o.plot_path}},
                    {{"--study", o.study_path},
                     {"--model", o.model_path},
                     archive_input(o.archive),
                     archive_lock_input(o.archive)});
  if (!o.plot_path.empty()) io::check_plot_path(o.plot_path, "--plot");
  tune::Study study = tune::load_study(o.study_path);
  const bool in_file = study.source.contains("schedule");
  if (in_file && !o.grid.empty()) {
    throw std::invalid_argument("--grid: not with a study that gives its grid (" + o.study_path +
                                ": 'schedule'); remove one of them");
  }
  if (!in_file && o.grid.empty()) {
    throw std::invalid_argument(
        "a schedule needs a grid: --grid theta_ref_deg=start:stop:step "
        "payload_kg=start:stop:step, or the study's 'schedule' key");
  }
  const tune::ScheduleGrid grid =
      in_file ? in_study_terms(
                    o.study_path,
                    [&] { return tune::parse_schedule_grid(study.source["schedule"], "schedule"); })
              : tune::parse_grid_items(o.grid, "--grid");
  tune::TuneRequest& request = study.request;
  request.allow_model_mismatch = o.allow_model_mismatch;
  const bool needs_model = tune::uses_surrogate(request.strategy);
  if (!needs_model && (!o.model_path.empty() || o.allow_model_mismatch)) {
    throw std::invalid_argument(
        std::string(o.model_path.empty() ? "--allow-model-mismatch" : "--model") +
        ": the study's " + std::string(tune::strategy_name(request.strategy)) +
        " strategy uses the simulator only, no model");
  }
  const bool terminal = stderr_is_terminal();
  surrogate::Model model;
  std::optional<tune::DefaultSurrogate> built;
  if (needs_model) {
    if (!o.model_path.empty()) {
      model = load_model_file(o.model_path);
    } else {
      // The library says which network the schedule needs: the study's, over the grid.
      built = in_study_terms(o.study_path, [&] {
        return build_default_surrogate(tune::default_surrogate_options(request, grid));
      });
      model = std::move(built->model);
    }
    request.model = &model;  // tune() checks it was made for this study's oracle
  }
  const auto archive = open_archive(o.archive);  // every point's oracle runs
  request.archive = archive.get();
  tune::ScheduleOptions options;
  options.threads = o.threads;
  if (terminal) {
    options.progress = [](std::size_t done, std::size_t total) {
      std::fprintf(stderr, "\rflextune: schedule: %zu of %zu points tuned", done, total);
      if (done == total) std::fprintf(stderr, "\n");
    };
  }
  const tune::Schedule schedule =
      in_study_terms(o.study_path, [&] { return tune::build_schedule(study, grid, options); });
  schedule.save(o.out_path);
  if (!o.csv_path.empty()) schedule.save_csv(o.csv_path);

  if (o.json) {
    nlohmann::json infeasible = nlohmann::json::array();
    for (const tune::SchedulePoint& p : schedule.points) {
      if (!p.feasible) {
        infeasible.push_back({{"theta_ref_deg", p.theta_ref_deg}, {"payload_kg", p.payload_kg}});
      }
    }
    nlohmann::json j = {{"out", o.out_path},
                        {"grid", grid.to_json()},
                        {"points", schedule.points.size()},
                        {"feasible_points", schedule.feasible_count()},
                        {"infeasible", infeasible},
                        {"oracle_evaluations", schedule.oracle_evaluations},
                        {"surrogate_evaluations", schedule.surrogate_evaluations},
                        {"wall_time_s", schedule.wall_time_s},
                        {"threads", schedule.threads},
                        {"strategy", schedule.strategy},
                        {"refinement", schedule.refinement}};
    j["csv"] = o.csv_path.empty() ? nlohmann::json(nullptr) : nlohmann::json(o.csv_path);
    j["surrogate_build_time_s"] =
        built ? nlohmann::json(built->build_time_s) : nlohmann::json(nullptr);
    j["surrogate_from_cache"] = built ? nlohmann::json(built->from_cache) : nlohmann::json(nullptr);
    print_json(j);
  } else {
    std::printf("%s", schedule.brief_report().c_str());
    if (built) {
      std::printf("surrogate: %s (%s s)\n",
                  built->from_cache ? "the default, from its cache" : "the default, built",
                  util::number_text(built->build_time_s).c_str());
    }
    std::printf("written: %s%s\n", o.out_path.c_str(),
                o.csv_path.empty() ? "" : (", " + o.csv_path).c_str());
  }
  // Plotted after the result is written and printed: a plot that fails must not lose them.
  if (!o.plot_path.empty()) tune::plot_schedule(schedule, o.plot_path);
  const std::size_t infeasible = schedule.points.size() - schedule.feasible_count();
  if (infeasible > 0) {
    std::fprintf(stderr, "flextune: %zu of %zu grid points not feasible (kept, marked)\n",
                 infeasible, schedule.points.size());
    return 3;
  }
  return 0;
}

int run_evaluate(const ScheduleCliOptions& o) {
  const tune::Schedule schedule = tune::Schedule::load(o.evaluate_path);
  tune::ScheduleEvaluation e;
  try {
    e = schedule.evaluate(o.theta_ref_deg, o.payload_kg);
  } catch (const tune::ScheduleInfeasible& x) {
    std::fprintf(stderr, "flextune: %s: %s\n", o.evaluate_path.c_str(), x.what());
    return 3;
  } catch (const std::invalid_argument& x) {
    throw std::invalid_argument(o.evaluate_path + ": " + x.what());
  }
  if (o.json) {
    nlohmann::json j = e.to_json();
    j["schedule"] = o.evaluate_path;
    j["interpolation"] = {
        {"method", "bilinear"},
        {"kvc", std::string(tune::kvc_interpolation_name(schedule.kvc_interpolation))}};
    print_json(j);
  } else {
    std::printf(
        "gains at theta_ref_deg %s, payload_kg %s (%s):\n",
        util::number_text(e.theta_ref_deg).c_str(), util::number_text(e.payload_kg).c_str(),
        e.corners.size() == 1
            ? "a grid point"
            : ("bilinear between " + std::to_string(e.corners.size()) + " grid points, kvc " +
               std::string(tune::kvc_interpolation_name(schedule.kvc_interpolation)))
                  .c_str());
    for (std::size_t k = 0; k < e.gains.size(); ++k) {
      std::printf("  %s = %s\n", e.gain_names[k].c_str(), util::number_text(e.gains[k]).c_str());
    }
  }
  return 0;
}

}  // namespace

void add_schedule_command(CLI::App& app) {
  auto o = std::make_shared<ScheduleCliOptions>();
  CLI::App* cmd = app.add_subcommand(
      "schedule", "gains tuned over a grid of tasks (theta_ref x payload), or interpolated");
  CLI::Option* study = cmd->add_option(
      "--study", o->study_path, "the study to tune at every grid point (see flextune study)");
  CLI::Option* grid =
      cmd->add_option("--grid", o->grid,
                      "theta_ref_deg=start:stop:step payload_kg=start:stop:step (stop included; "
                      "or the study's 'schedule' key)");
  CLI::Option* out = cmd->add_option("--out", o->out_path, "the schedule file to write (JSON)");
  CLI::Option* csv = cmd->add_option("--csv", o->csv_path, "also a CSV, one row per grid point");
  CLI::Option* plot = cmd->add_option(
      "--plot", o->plot_path, "heat maps of the tuned Kvc and the oracle's objective (.png, .svg)");
  CLI::Option* model = cmd->add_option(
      "--model", o->model_path,
      "surrogate model JSON file (default: the study's default surrogate over the grid)");
  CLI::Option* allow = cmd->add_flag(
      "--allow-model-mismatch", o->allow_model_mismatch,
      "use a --model made for another plant, law, horizon, integrator or actuator limit (warns)");
  CLI::Option* threads =
      cmd->add_option("--threads", o->threads, "grid points tuned at once (0: one per core)")
          ->check(unsigned_in(kMaxThreads))
          ->capture_default_str();
  CLI::Option* evaluate =
      cmd->add_option("--evaluate", o->evaluate_path,
                      "a schedule file: print its gains at --theta-ref-deg, --payload-kg");
  CLI::Option* theta = cmd->add_option("--theta-ref-deg", o->theta_ref_deg,
                                       "with --evaluate: the task's step reference (deg)")
                           ->check(finite_number());
  CLI::Option* payload =
      cmd->add_option("--payload-kg", o->payload_kg, "with --evaluate: the task's payload (kg)")
          ->check(finite_number());
  cmd->add_flag("--json", o->json, "print one JSON object");
  add_archive_options(*cmd, o->archive);
  cmd->callback([o, study, grid, out, csv, plot, model, allow, threads, evaluate, theta, payload] {
    int code = 0;
    if (evaluate->count() > 0) {
      for (const CLI::Option* option : {study, grid, out, csv, plot, model, allow, threads}) {
        if (option->count() > 0) {
          throw std::invalid_argument(option->get_name() +
                                      ": not with --evaluate (it reads a schedule already built)");
        }
      }
      if (!o->archive.path.empty() || o->archive.disabled) {
        throw std::invalid_argument(
            std::string(o->archive.disabled ? "--no-archive" : "--archive") +
            ": not with --evaluate (it runs no simulation)");
      }
      for (const CLI::Option* option : {theta, payload}) {
        if (option->count() == 0) {
          throw std::invalid_argument("--evaluate needs " + option->get_name() +
                                      " (the task to interpolate at)");
        }
      }
      code = run_evaluate(*o);
    } else {
      for (const CLI::Option* option : {theta, payload}) {
        if (option->count() > 0) {
          throw std::invalid_argument(option->get_name() +
                                      ": only with --evaluate (a schedule's tasks are its grid)");
        }
      }
      if (study->count() == 0) {
        throw std::invalid_argument(
            "schedule: give --study s.json --out schedule.json (to build one) or --evaluate "
            "schedule.json --theta-ref-deg D --payload-kg M");
      }
      if (out->count() == 0) {
        throw std::invalid_argument("--out: the schedule file to write is required");
      }
      code = run_build(*o);
    }
    if (code != 0) throw CLI::RuntimeError(code);
  });
}

}  // namespace flextune::cli
