// Data set generation: runs the oracle (sim::simulate) on a space-filling design over the
// arm's five inputs, in a pool of threads (and on MPI ranks, data/farm.hpp), checkpointing
// to disk so that an interrupted run resumes where it stopped; a part of the design
// (data/shard.hpp) for job arrays.
#pragma once

#include <flextune/control/law.hpp>
#include <flextune/data/dataset.hpp>
#include <flextune/data/design.hpp>
#include <flextune/data/farm.hpp>
#include <flextune/data/shard.hpp>
#include <flextune/io/file_lock.hpp>
#include <flextune/plant/arm.hpp>
#include <flextune/sim/metric.hpp>
#include <flextune/sim/simulator.hpp>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace flextune::data {

struct GenerateOptions {
  std::size_t n = 220;  ///< patterns, > 0
  DesignKind design = DesignKind::lhs;
  std::uint64_t seed = 1;
  /// Must be the arm's five variables, in order (theta_ref_deg, payload_kg, kp, kd, kvc);
  /// only their ranges may change.
  Domain domain = Domain::arm_default();
  /// The arm; its payload_mass_kg is replaced by each pattern's payload_kg.
  plant::ArmParams plant;
  std::string law = "mpid";  ///< control::make_law name
  double t_final_s = 10.0;   ///< criterion horizon (DESIGN §3), > 0
  /// Record the metric columns (recorded_metrics()): each run then observes every DESIGN
  /// §9 metric (the 1 ms grid and the extra quadratures), which costs more per run. Needs
  /// a θref range without 0 (the metrics are relative to the step).
  bool record_metrics = false;
  /// Actuator saturation |u| ≤ u_max applied in the plant (V), > 0; infinity: none.
  double max_abs_command_V = std::numeric_limits<double>::infinity();
  /// Wall-clock limit of each oracle run (s), > 0; infinity (the default): none. A run past
  /// it is a failed row (Dataset::failed), never unstable. Off by default: a row must not
  /// depend on the machine's load, and a dop853 run is bounded by its step budget anyway
  /// (sim::SimulationOptions::wall_time_limit_s). In the batch oracle a run's wall time is
  /// its pack's (8 runs advance together), so allow ~8 runs' time. Not part of the recipe.
  double eval_time_limit_s = std::numeric_limits<double>::infinity();
  /// Re-runs of a failed evaluation, 0 to kMaxRetries (Dakota's failure capture "retry");
  /// the first attempt that does not fail is kept. Not part of the recipe.
  unsigned retries = 0;
  static constexpr unsigned kMaxRetries = 100;
  /// On resume: the saved failed rows are computed again (with `retries`) instead of kept.
  /// Saved rows that did not fail (stable or unstable) are never recomputed.
  bool retry_failed = false;
  /// Worker threads; 0: std::thread::hardware_concurrency() (at least 1).
  unsigned threads = 0;
  /// The part of the design this run computes (job arrays): shard.first(n) ... shard.end(n)
  /// only, recorded in the sidecar ("shard"), so a resume or a merge knows the part.
  /// Whole by default; validate() checks it against n.
  Shard shard;
  /// Evaluators beside the threads (MPI ranks), or none. Not part of the recipe: the rows
  /// are the same whoever computes them.
  std::shared_ptr<Farm> farm;
  /// With a farm: whether this process's `threads` evaluate too (false: it only
  /// schedules and writes). Without a farm the threads always evaluate.
  bool threads_evaluate = true;
  /// What the threads evaluate a chunk with; empty: evaluate_chunk (the oracle). Not part
  /// of the recipe: the oracle elsewhere (tune::farm_evaluator, the same rows), or a
  /// stand-in for benchmarks of the schedule, never for data.
  ChunkEvaluator evaluator;
  /// Empty: generate in memory only. Otherwise the CSV (and its sidecar) is written there
  /// atomically, every `checkpoint_interval_s` of wall time and at the end; when it already
  /// exists with a matching sidecar, its rows are kept and only missing indices computed.
  std::filesystem::path out;
  double checkpoint_interval_s = 1.0;  ///< > 0
  /// Two runs on one `out` (two processes, or two calls in one) would overwrite each
  /// other's rows, so a run holds an exclusive lock on lock_path(out) from start to end
  /// (io::FileLock). When another run holds it, `refuse` throws std::runtime_error naming
  /// the file (not bad input, so not std::invalid_argument: the same call succeeds once
  /// the other run is done), `wait` blocks until it is free (a cache that the first run
  /// fills for the second). `held_by_caller`: the caller holds the lock already (staged
  /// designs, which call evaluate_points once per stage, lock once for all stages).
  enum class OutLock { refuse, wait, held_by_caller };
  OutLock out_lock = OutLock::refuse;

  /// Throws std::invalid_argument naming the offending field and value.
  void validate() const;
};

struct Progress {
  std::size_t done = 0;      ///< rows available (resumed + computed)
  std::size_t total = 0;     ///< n (a shard: its rows)
  std::size_t resumed = 0;   ///< rows taken from an earlier run
  std::size_t unstable = 0;  ///< among done (diverged; failed rows not counted)
  std::size_t failed = 0;    ///< among done: failed evaluations
  double elapsed_s = 0;
};
/// Called from the coordinating thread after each finished pattern; returning false
/// stops the run (a final checkpoint is written, so it can be resumed).
using ProgressCallback = std::function<bool(const Progress&)>;

struct GenerateSummary {
  std::size_t resumed_rows = 0;
  std::size_t computed_rows = 0;
  /// Rows recomputed because they had failed (retry_failed); among computed_rows.
  std::size_t retried_rows = 0;
  /// Failed rows in the data set at the end (resumed or computed): not training patterns.
  std::size_t failed_rows = 0;
  /// Every row of the run (all n, or the shard's) present; failed rows count as present
  /// (a rerun with retry_failed computes them again).
  bool complete = false;
  double wall_time_s = 0;
  unsigned threads = 0;
  std::size_t ranks = 1;  ///< 1 + options.farm->workers(); 1 without a farm
  /// Patterns computed in this run by each rank, rank 0 (this process's threads) first;
  /// their sum is computed_rows.
  std::vector<std::size_t> patterns_per_rank;
};

/// The lock file of a data set: beside the file a write to `out` reaches (symlinks
/// followed), "<file>.lock"; it exists only while a run holds it.
std::filesystem::path lock_path(const std::filesystem::path& out);

/// The lock a run with these options holds (see GenerateOptions::out_lock): none for an
/// in-memory run or `held_by_caller`. Checks first that `out` can be written
/// (io::check_writable), so a missing folder is reported as such.
std::optional<io::FileLock> lock_output(const GenerateOptions& options);

/// The provenance (sidecar) a run with these options writes and a resume must match: also
/// "metrics" (the names of the metric columns, [] when not recorded), "u_max_V" (null
/// for no saturation) and, for a part of the design only, "shard" (shard_provenance).
nlohmann::json generation_provenance(const GenerateOptions& options);

/// What decides a row's values once its design point is given: the flextune version, the
/// plant without its payload, the law, the horizon, the metric columns, the actuator limit,
/// the integrator, and the failure handling (wall-clock limit, retries). The design, n,
/// seed and shard are not in it. A farm's workers evaluate with their own options, so the
/// MPI farm checks theirs against rank 0's with it (farm/mpi_farm.hpp).
nlohmann::json evaluation_provenance(const GenerateOptions& options);

/// The metrics a data set with record_metrics holds, in column order: every metric of
/// sim::all_metrics() but the criterion, which has its own column.
const std::vector<sim::Metric>& recorded_metrics();
/// Their names (sim::metric_name), the columns' names, in the same order.
const std::vector<std::string>& recorded_metric_names();

/// Generates (or completes) the data set; rows are in design-index order. Misuse throws
/// std::invalid_argument; an existing `out` whose sidecar does not match the options is
/// refused with the differing field named.
Dataset generate(const GenerateOptions& options, const ProgressCallback& progress = {},
                 GenerateSummary* summary = nullptr);

/// The engine behind generate(), for designs made in stages (surrogate/adaptive_design):
/// runs the oracle on `points` (physical units; row i = index i), resuming from and
/// checkpointing to `options.out` under `provenance` (the sidecar; options.n, design and
/// seed are not used; options.shard is: only its indices are computed). With `later_rows_allowed`,
/// the file may also hold rows of a later stage (indices ≥ points.size()): then every row of this
/// stage must be there, and the file is left untouched.
Dataset evaluate_points(const GenerateOptions& options,
                        const std::vector<std::vector<double>>& points,
                        const nlohmann::json& provenance, bool later_rows_allowed,
                        const ProgressCallback& progress = {}, GenerateSummary* summary = nullptr);

/// A pattern's oracle run as evaluate_chunk makes it, from its design point x (θref deg,
/// payload kg, Kp, Kd, Kvc): the plant with x's payload, the gains, and the simulation
/// options (θref, horizon, actuator limit, wall-clock limit, the metrics when recorded).
/// For evaluators that run the oracle elsewhere (tune::farm_evaluator) and must give the
/// same rows.
plant::ArmParams pattern_plant(const GenerateOptions& options, const std::vector<double>& x);
control::Gains pattern_gains(const std::vector<double>& x);
sim::SimulationOptions pattern_options(const GenerateOptions& options,
                                       const std::vector<double>& x);
/// The row a run gives: stable, criterion (+inf unstable, NaN failed), reason, metrics.
PatternResult pattern_result(const GenerateOptions& options, const sim::SimulationResult& run);

/// The design points of the options, in physical units (row i = design index i).
std::vector<std::vector<double>> design_points(const GenerateOptions& options);

/// Plant parameters as a JSON object of DESIGN §1 symbols without Mt (which varies per
/// pattern), for provenance.
nlohmann::json plant_provenance(const plant::ArmParams& params);

/// An actuator limit (V) as provenance records it: the number, or null for none (infinity,
/// which JSON cannot hold).
nlohmann::json actuator_limit_provenance(double max_abs_command_V);

/// Integrator settings as a JSON object (method, erk_table, relative_tolerance,
/// absolute_tolerance, max_steps), for provenance.
nlohmann::json integrator_provenance(const sim::IntegratorSettings& settings);

/// The integrator settings the generator runs the oracle with: the simulator's defaults
/// (GenerateOptions has no integrator settings).
sim::IntegratorSettings generator_integrator();

/// What the criterion column holds, as recorded in the provenance.
inline constexpr const char* kCriterionDescription =
    "integral of delta^2 e^t dt (m^2 s); inf when the run diverged";

}  // namespace flextune::data
