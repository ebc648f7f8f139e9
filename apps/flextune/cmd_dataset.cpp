// flextune dataset: oracle patterns on a space-filling design (DESIGN §5).
#include "cli_common.hpp"
#include "commands.hpp"

#include <flextune/data/generate.hpp>
#include <flextune/io/atomic_file.hpp>
#include <flextune/io/json_file.hpp>
#include <flextune/surrogate/adaptive_design.hpp>

#include <unistd.h>

#include <cstdio>
#include <memory>
#include <stdexcept>

namespace flextune::cli {

namespace {

struct DatasetOptions {
  std::size_t n = 220;
  std::string design = "lhs";
  std::uint64_t seed = 1;
  std::string domain_file;
  std::string out;
  unsigned threads = 0;
  std::string law = "mpid";
  double t_final_s = 10.0;
  bool metrics = false;
  double u_max_V = 0.0;  ///< 0: no saturation
  bool json = false;
  PlantOptions plant;
  surrogate::AdaptiveDesignOptions adaptive;
};

void run_dataset(const DatasetOptions& opt) {
  io::check_outputs({{"--out", opt.out}},
                    {{"--domain", opt.domain_file}, {"--plant", opt.plant.plant_file}});
  data::GenerateOptions g;
  g.n = opt.n;
  const bool adaptive = opt.design == "adaptive";
  g.design = adaptive ? data::DesignKind::lhs : data::parse_design(opt.design);
  g.seed = opt.seed;
  if (!opt.domain_file.empty()) {
    g.domain.apply_json(io::read_json_file(opt.domain_file), opt.domain_file);
  }
  g.plant = arm_params(opt.plant, g.domain.variables[1].lower);
  g.law = opt.law;
  g.t_final_s = opt.t_final_s;
  g.record_metrics = opt.metrics;
  if (opt.u_max_V > 0) g.max_abs_command_V = opt.u_max_V;  // 0: none (checked >= 0)
  g.threads = opt.threads;
  g.out = opt.out;

  // Progress goes to a terminal only: a redirected stderr (logs, CI) stays clean.
  const bool tty = ::isatty(STDERR_FILENO) == 1;
  data::ProgressCallback progress;
  if (tty) {
    progress = [](const data::Progress& p) {
      std::fprintf(stderr,
                   "\rflextune dataset: %zu/%zu patterns (%zu unstable, %zu resumed) %.1f s",
                   p.done, p.total, p.unstable, p.resumed, p.elapsed_s);
      std::fflush(stderr);
      return true;
    };
  }
  data::GenerateSummary summary;
  const data::Dataset d = adaptive
                              ? surrogate::generate_adaptive(g, opt.adaptive, progress, &summary)
                              : data::generate(g, progress, &summary);
  if (tty) std::fprintf(stderr, "\n");
  const std::size_t unstable = d.size() - d.stable_count();
  if (opt.json) {
    print_json({{"out", opt.out},
                {"n", d.size()},
                {"unstable", unstable},
                {"resumed", summary.resumed_rows},
                {"computed", summary.computed_rows},
                {"threads", summary.threads},
                {"wall_time_s", summary.wall_time_s},
                {"design", opt.design},
                {"seed", opt.seed},
                {"metrics", d.metric_names},
                {"u_max_V", data::actuator_limit_provenance(g.max_abs_command_V)}});
  } else {
    std::printf(
        "wrote %s: %zu patterns (%zu unstable), %zu computed, %zu resumed, %.2f s on %u threads\n",
        opt.out.c_str(), d.size(), unstable, summary.computed_rows, summary.resumed_rows,
        summary.wall_time_s, summary.threads);
  }
}

}  // namespace

void add_dataset_command(CLI::App& app) {
  auto opt = std::make_shared<DatasetOptions>();
  CLI::App* cmd = app.add_subcommand(
      "dataset",
      "run the simulator on a design (space-filling or adaptive) of (theta_ref, Mt, Kp, Kd, Kvc)");
  cmd->add_option("--n", opt->n, "number of patterns")
      ->check(unsigned_in(10'000'000))
      ->capture_default_str();
  cmd->add_option("--design", opt->design,
                  "lhs, sobol, random, or adaptive (an LHS share, then stages chosen by a "
                  "screening model around the stability cliff)")
      ->capture_default_str();
  CLI::Option* fraction =
      cmd->add_option("--initial-fraction", opt->adaptive.initial_fraction,
                      "adaptive: share of the patterns in the first (LHS) stage")
          ->check(finite_number())
          ->capture_default_str();
  CLI::Option* rounds =
      cmd->add_option("--rounds", opt->adaptive.rounds, "adaptive: further stages")
          ->check(integer())
          ->capture_default_str();
  CLI::Option* candidates =
      cmd->add_option("--candidates-per-point", opt->adaptive.candidates_per_point,
                      "adaptive: candidates scored per point chosen")
          ->check(unsigned_in(std::numeric_limits<std::size_t>::max()))
          ->capture_default_str();
  cmd->add_option("--seed", opt->seed, "seed of the design")
      ->check(unsigned_in(std::numeric_limits<std::uint64_t>::max()))
      ->capture_default_str();
  cmd->add_option("--domain", opt->domain_file,
                  "JSON file with an object of ranges overriding the default domain, e.g. "
                  "{\"kvc\": [0, 5e5]}");
  cmd->add_option("--out", opt->out, "CSV file (resumed if it exists with a matching sidecar)")
      ->required();
  cmd->add_option("--threads", opt->threads, "worker threads (0: all cores)")
      ->check(unsigned_in(kMaxThreads))
      ->capture_default_str();
  cmd->add_option("--law", opt->law, "control law: pd, mpid, mpid-relay")->capture_default_str();
  cmd->add_option("--t-final-s", opt->t_final_s, "criterion horizon ts (s)")
      ->check(horizon_s(kMaxArmHorizon_s))
      ->capture_default_str();
  cmd->add_flag("--metrics", opt->metrics,
                "also record every DESIGN 9 metric per run (settling_time_s, overshoot_percent, "
                "..., one column each; each run costs about 1.5 times as much)");
  cmd->add_option("--u-max", opt->u_max_V, "actuator saturation |u| <= u_max (V); 0: none")
      ->check(non_negative_number());
  cmd->add_flag("--json", opt->json, "print a JSON summary");
  add_plant_options(*cmd, opt->plant);
  cmd->callback([opt, fraction, rounds, candidates] {
    if (opt->design != "adaptive" &&
        (fraction->count() + rounds->count() + candidates->count()) > 0) {
      throw std::invalid_argument(
          "--initial-fraction, --rounds and --candidates-per-point apply to --design adaptive "
          "only");
    }
    run_dataset(*opt);
  });
}

}  // namespace flextune::cli
