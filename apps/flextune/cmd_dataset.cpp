// flextune dataset: oracle patterns on a space-filling design (DESIGN §5).
#include "cli_common.hpp"
#include "cli_mpi.hpp"
#include "commands.hpp"

#include <flextune/data/generate.hpp>
#include <flextune/io/atomic_file.hpp>
#include <flextune/io/json_file.hpp>
#include <flextune/surrogate/adaptive_design.hpp>

#ifdef FLEXTUNE_WITH_MPI
#include <flextune/farm/mpi_farm.hpp>
#endif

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
  bool threads_given = false;  ///< --threads on the command line (its MPI default differs)
  std::string shard;           ///< "i/n"; empty: the whole design
  double checkpoint_interval_s = 1.0;
  std::string law = "mpid";
  double t_final_s = 10.0;
  bool metrics = false;
  double u_max_V = 0.0;            ///< 0: no saturation
  double eval_time_limit_s = 0.0;  ///< 0 (not given): no limit
  unsigned retries = 0;
  bool retry_failed = false;
  bool json = false;
  PlantOptions plant;
  surrogate::AdaptiveDesignOptions adaptive;
};

// The recipe the options describe (the same on every rank of an MPI job).
data::GenerateOptions generate_options(const DatasetOptions& opt) {
  data::GenerateOptions g;
  g.n = opt.n;
  const bool adaptive = opt.design == "adaptive";
  g.design = adaptive ? data::DesignKind::lhs : data::parse_design(opt.design);
  g.seed = opt.seed;
  if (!opt.domain_file.empty()) {
    g.domain.apply_json(io::read_json_file(opt.domain_file), opt.domain_file);
  }
  g.plant = arm_params(opt.plant, g.domain.variables[1].lower, "--domain's payload_kg lower bound");
  g.law = opt.law;
  g.t_final_s = opt.t_final_s;
  g.record_metrics = opt.metrics;
  if (opt.u_max_V > 0) g.max_abs_command_V = opt.u_max_V;  // 0: none (checked >= 0)
  if (opt.eval_time_limit_s > 0) g.eval_time_limit_s = opt.eval_time_limit_s;
  g.retries = opt.retries;
  g.retry_failed = opt.retry_failed;
  g.threads = opt.threads;
  g.out = opt.out;
  g.checkpoint_interval_s = opt.checkpoint_interval_s;
  if (adaptive && opt.retry_failed) {
    // Each stage was chosen from the rows before it, failed ones included: recomputing
    // them would leave the later stages chosen from other data.
    throw std::invalid_argument(
        "--retry-failed: applies to lhs, sobol and random designs (an adaptive design chose "
        "its later stages from the rows it has, failed ones included)");
  }
  if (!opt.shard.empty()) {
    if (adaptive) {
      throw std::invalid_argument(
          "--shard " + opt.shard +
          ": applies to lhs, sobol and random designs (an adaptive design chooses each stage "
          "from all the rows before it)");
    }
    g.shard = data::Shard::parse(opt.shard, "--shard");
    try {
      g.shard.validate(g.n);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string("--shard: ") + e.what());
    }
  }
  return g;
}

void run_dataset(const DatasetOptions& opt) {
  const MpiPlace& mpi = mpi_place();
#ifdef FLEXTUNE_WITH_MPI
  if (mpi.rank != 0) {
    // A worker: evaluates what rank 0 sends; rank 0 reports every error, this rank's too.
    data::GenerateOptions g;
    std::string error;
    try {
      g = generate_options(opt);
    } catch (const std::exception& e) {
      error = e.what();
    }
    (void)farm::serve_worker(g, error);
    return;
  }
  // First, so that whatever fails below still releases the workers (~MpiFarm).
  std::shared_ptr<farm::MpiFarm> mpi_farm;
  if (mpi.size > 1) mpi_farm = std::make_shared<farm::MpiFarm>();
#endif
  io::check_outputs({{"--out", opt.out}},
                    {{"--domain", opt.domain_file}, {"--plant", opt.plant.plant_file}});
  data::GenerateOptions g = generate_options(opt);
  const bool adaptive = opt.design == "adaptive";
#ifdef FLEXTUNE_WITH_MPI
  g.farm = mpi_farm;
  if (mpi_farm) {
    // One evaluating thread on rank 0 beside one per worker rank (one rank per core);
    // --threads 0 leaves rank 0 to schedule and write only.
    g.threads = opt.threads_given ? opt.threads : 1;
    g.threads_evaluate = g.threads > 0;
  }
#endif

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
  const std::size_t unstable = d.unstable_count();
  if (opt.json) {
    print_json({{"out", opt.out},
                {"n", d.size()},
                {"unstable", unstable},
                {"failed", summary.failed_rows},
                {"retried_failed_rows", summary.retried_rows},
                {"resumed", summary.resumed_rows},
                {"computed", summary.computed_rows},
                {"threads", summary.threads},
                {"ranks", mpi.size},
                {"patterns_per_rank", summary.patterns_per_rank},
                {"shard", opt.shard.empty() ? nlohmann::json(nullptr) : nlohmann::json(opt.shard)},
                {"wall_time_s", summary.wall_time_s},
                {"design", opt.design},
                {"seed", opt.seed},
                {"metrics", d.metric_names},
                {"u_max_V", data::actuator_limit_provenance(g.max_abs_command_V)}});
  } else {
    // The failed count only when there are any: the line stays as it was otherwise.
    const std::string failed =
        summary.failed_rows > 0 ? ", " + std::to_string(summary.failed_rows) + " failed" : "";
    std::printf(
        "wrote %s: %zu patterns (%zu unstable%s), %zu computed, %zu resumed, %.2f s on %u "
        "threads\n",
        opt.out.c_str(), d.size(), unstable, failed.c_str(), summary.computed_rows,
        summary.resumed_rows, summary.wall_time_s, summary.threads);
    if (summary.failed_rows > 0) {
      std::printf(
          "%zu failed evaluations (criterion nan, reason 'failed: ...'; not training patterns): "
          "rerun with --retry-failed to compute them again\n",
          summary.failed_rows);
    }
    if (mpi.size > 1) {
      std::printf("MPI: %d ranks (rank 0 with its threads, then one per rank): %s patterns\n",
                  mpi.size, nlohmann::json(summary.patterns_per_rank).dump().c_str());
    }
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
  CLI::Option* disagreement =
      cmd->add_option("--disagreement-weight", opt->adaptive.disagreement_weight,
                      "adaptive: weight of the screening committee's spread of log C (per "
                      "e-fold) in a candidate's score")
          ->check(finite_number())
          ->capture_default_str();
  cmd->add_option("--seed", opt->seed, "seed of the design")
      ->check(unsigned_in(std::numeric_limits<std::uint64_t>::max()))
      ->capture_default_str();
  cmd->add_option("--domain", opt->domain_file,
                  "JSON file with an object of ranges overriding the default domain, e.g. "
                  "{\"kvc\": [0, 5e5]}");
  cmd->add_option("--out", opt->out, "CSV file (resumed if it exists with a matching sidecar)")
      ->required();
  CLI::Option* threads =
      cmd->add_option("--threads", opt->threads,
                      "worker threads (0: all cores); under mpirun rank 0's evaluating threads "
                      "(default 1; 0: rank 0 only schedules and writes)")
          ->check(unsigned_in(kMaxThreads))
          ->capture_default_str();
  cmd->add_option("--shard", opt->shard,
                  "compute part i of n of the design (1 <= i <= n) into --out; flextune merge "
                  "combines the parts");
  cmd->add_option("--checkpoint-interval-s", opt->checkpoint_interval_s,
                  "wall time between checkpoints of --out (s); a run stopped or killed loses at "
                  "most the rows of this much time")
      ->check(positive_number())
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
  cmd->add_option("--eval-time-limit-s", opt->eval_time_limit_s,
                  "wall-clock limit of each simulator run (s); a run past it is a failed row "
                  "(reason 'failed: wall-clock limit ...'), not unstable. Default: none")
      ->check(positive_number());
  cmd->add_option("--retries", opt->retries, "re-runs of a failed evaluation")
      ->check(unsigned_in(data::GenerateOptions::kMaxRetries))
      ->capture_default_str();
  cmd->add_flag("--retry-failed", opt->retry_failed,
                "on resume, compute the saved failed rows again (saved results are kept)");
  cmd->add_flag("--json", opt->json, "print a JSON summary");
  add_plant_options(*cmd, opt->plant);
  cmd->callback([opt, fraction, rounds, candidates, disagreement, threads] {
    opt->threads_given = threads->count() > 0;
    if (opt->design != "adaptive" &&
        (fraction->count() + rounds->count() + candidates->count() + disagreement->count()) > 0) {
      throw std::invalid_argument(
          "--initial-fraction, --rounds, --candidates-per-point and --disagreement-weight apply "
          "to --design adaptive only");
    }
    run_dataset(*opt);
  });
}

}  // namespace flextune::cli
