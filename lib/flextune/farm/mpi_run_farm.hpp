// The MPI farm for any oracle runs (tune::RunFarm): what `mpirun -np P flextune sweep|tune|
// study|schedule ...` installs on rank 0, so that every OracleObjective run of the command —
// the sweep's grid, robust samples and verification sets, a schedule's tunings, the learning
// loop's batches — is evaluated on P ranks. Ranks 1 … P-1 run serve_run_worker(); they
// need nothing of the command line, because each message carries complete run keys
// (archive::RunKey: plant, law, gains, options) and its answer the results bit for bit
// (archive::result_bytes, plus the failure flag). Rank 0 alone reads and writes files (the
// archive included: it sits above the farm, in ArchivedObjective).
//
// Scheduling. Callers (any threads of rank 0) queue their keys; a dispatcher thread, the only
// one that calls MPI (MPI_THREAD_SERIALIZED), hands chunks of queued keys to the workers,
// kChunksAhead per worker so that none waits for rank 0's answer, and an evaluator thread
// on rank 0 takes chunks from the same queue once every worker holds its kChunksAhead:
// rank 0 is one of the P evaluators, as its threads are in a data set's farm, and workers
// come first (their chunks travel while rank 0 evaluates). A lone run with nothing at the
// workers (a sequential strategy: DIRECT-L, BOBYQA, the grid) is rank 0's: a round trip
// to a worker, its poll included, cost ~3 ms a run on this loaded machine against 0.3 ms
// for the run. Chunk sizes
// follow the data set farm's rule (guided self-scheduling between bounds sized from the measured
// time per run, farm/mpi_farm.hpp). Chunks mix keys of different callers, so single runs asked for
// by many threads at once (robust samples, schedule points) still travel several to a message.
//
// A rank that dies ends the job, as for data sets (Open MPI 4 has no fault tolerance); the
// archive, written by rank 0 as results arrive, keeps every run that completed.
#pragma once

#include <flextune/tune/run_farm.hpp>

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace flextune::farm {

/// Rank 0's side, on MPI_COMM_WORLD. Needs an MpiSession of size ≥ 2.
class MpiRunFarm final : public tune::RunFarm {
 public:
  /// Starts the dispatcher and rank 0's evaluator thread.
  MpiRunFarm();
  /// finish(), if not done yet.
  ~MpiRunFarm() override;
  MpiRunFarm(const MpiRunFarm&) = delete;
  MpiRunFarm& operator=(const MpiRunFarm&) = delete;

  std::vector<sim::SimulationResult> run(const std::vector<archive::RunKey>& keys) override;
  /// Two runs per rank: what keeps every rank busy (one evaluated, one waiting).
  std::size_t capacity() const override;
  std::size_t ranks() const { return workers_ + 1; }
  /// Runs evaluated by each rank so far, rank 0 first.
  std::vector<std::size_t> runs_per_rank() const;
  /// Waits for the runs in flight, tells every worker to return from serve_run_worker() and
  /// stops the threads. Idempotent; run() afterwards throws.
  void finish();

 private:
  struct Request;
  struct Item {
    Request* request;
    std::size_t index;
  };
  struct Chunk;
  /// The next chunk of the queue (mutex_ held), sized for `evaluators` ranks.
  std::vector<Item> take_locked(std::size_t evaluators);
  /// One run queued and none at a worker (mutex_ held): rank 0's to evaluate.
  bool lone_run_locked() const;
  void dispatch();       ///< the dispatcher thread: the workers' chunks, the only MPI calls
  void evaluate_here();  ///< rank 0's evaluator thread

  std::size_t workers_ = 0;
  mutable std::mutex mutex_;
  std::condition_variable work_;  ///< queued keys, or stopping (evaluators, dispatcher)
  std::condition_variable done_;  ///< a request completed (callers)
  std::deque<Item> queue_;
  std::vector<std::size_t> runs_per_rank_;
  double evaluated_wall_s_ = 0;  ///< measured time of the runs evaluated, for chunk sizes
  std::size_t evaluated_runs_ = 0;
  bool workers_full_ = false;    ///< every worker holds kChunksAhead chunks: rank 0 may take one
  std::size_t chunks_out_ = 0;   ///< chunks at the workers
  bool evaluator_idle_ = false;  ///< rank 0's evaluator is waiting for work
  bool stopping_ = false;
  bool finished_ = false;
  std::thread dispatcher_, evaluator_;
};

/// A worker rank's loop: evaluates every chunk of run keys rank 0 sends (tune::run_locally
/// on one thread) until rank 0 says stop; returns the runs evaluated. A chunk that cannot
/// be decoded or run is answered with the error, which rank 0 raises in the caller.
std::size_t serve_run_worker();

}  // namespace flextune::farm
