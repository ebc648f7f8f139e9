// Where the oracle's runs happen (docs/scale-out.md). By default in this process: a batch
// through sim::simulate_batch on every core, a single run on the calling thread. A RunFarm
// installed with set_run_farm() takes them instead: OracleObjective hands it every run —
// single (evaluate, simulate_all_metrics) and batched (evaluate_all) — as an
// archive::RunKey, so the strategies, the sweep's grid, a schedule's tunings, robust samples
// and verification sets and the learning loop's batches all run wherever the farm runs them
// (the MPI farm: on every rank, farm/mpi_run_farm.hpp) without knowing it.
//
// A key holds everything that determines a run (the archive's exact key), so a farm needs
// nothing else from the caller; the wall-clock limit, which is not part of the key, travels
// in key.options as it is. A farm must return each result bit for bit as run_locally()
// computes it (every field but wall_time_s): the MPI farm's ranks run the same binary on the
// same inputs. So files and reports do not depend on whether, or where, a farm ran them.
//
// One farm per process, as MPI has one world: the CLI installs it under mpirun; a C++ user
// does the same around their calls (ScopedRunFarm). Runs that record a trajectory
// (sample_interval_s > 0) have no key and always run here.
#pragma once

#include <flextune/archive/run_key.hpp>
#include <flextune/data/farm.hpp>
#include <flextune/sim/simulator.hpp>

#include <cstddef>
#include <vector>

namespace flextune::tune {

class RunFarm {
 public:
  virtual ~RunFarm() = default;
  /// results[i]: the run keys[i] describes (key.archivable()), as run_locally() gives it.
  /// Thread-safe: threads of a robust set or a schedule call it at once. Misuse in a key
  /// (invalid options) and a farm that cannot run throw std::runtime_error.
  virtual std::vector<sim::SimulationResult> run(const std::vector<archive::RunKey>& keys) = 0;
  /// Runs it can take at once: callers that make single runs from several threads (robust
  /// samples, schedule points) start this many (oracle_threads()).
  virtual std::size_t capacity() const = 0;
};

/// The farm every OracleObjective sends its runs to from now on; not owned, must outlive its
/// use; nullptr: this process again.
void set_run_farm(RunFarm* farm);
/// The installed farm, or nullptr.
RunFarm* run_farm();

/// Installs a farm for a scope, restoring the previous one on exit.
class ScopedRunFarm {
 public:
  explicit ScopedRunFarm(RunFarm* farm) : previous_(run_farm()) { set_run_farm(farm); }
  ~ScopedRunFarm() { set_run_farm(previous_); }
  ScopedRunFarm(const ScopedRunFarm&) = delete;
  ScopedRunFarm& operator=(const ScopedRunFarm&) = delete;

 private:
  RunFarm* previous_;
};

/// Threads worth running single oracle calls on at once: the hardware's, or the installed
/// farm's capacity when that is larger (a thread waiting on a remote run costs no core).
unsigned oracle_threads();

/// The runs of the keys in this process: each key's plant built, its law made, all of them
/// through sim::simulate_batch on `threads` threads (0: every core). What a farm's worker
/// does with the keys it is sent. Throws std::invalid_argument for a key that is not
/// archivable or not a valid run.
std::vector<sim::SimulationResult> run_locally(const std::vector<archive::RunKey>& keys,
                                               unsigned threads);

/// A data set's chunk evaluator (data::GenerateOptions::evaluator) that runs each pattern
/// on `farm`: the keys of data::pattern_plant, pattern_gains and pattern_options, the rows
/// by data::pattern_result, so the file is the one data::evaluate_chunk would give. The
/// default surrogate's data set goes through it under mpirun; `farm` must outlive it.
data::ChunkEvaluator farm_evaluator(RunFarm& farm);

}  // namespace flextune::tune
