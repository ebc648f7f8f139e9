// The MPI evaluation farm (optional component, FLEXTUNE_WITH_MPI; library flextune_mpi):
// rank 0 runs generate() as usual, with an MpiFarm beside its threads, and alone reads and
// writes files; ranks 1 … P-1 run serve_worker(), which evaluates the chunks rank 0 sends.
//
// Scheduling is dynamic (self-scheduling): each worker holds kChunksAhead chunks of
// data::guided_chunk_size(remaining, P, lo) indices, between bounds lo and hi sized from the
// oracle's measured time per pattern (below), and gets the next one when it sends back the
// results of the oldest, so a slow rank simply takes fewer chunks and none waits for rank 0's
// answer. Every message is sent non-blocking (mpi_farm.cpp says why). The results are rows
// by design index, so the file does not depend on P or the schedule.
//
// A rank that dies ends the job (Open MPI 4 has no fault tolerance): rank 0's last
// checkpoint stays, and the rerun resumes from it without recomputing its rows.
#pragma once

#include <flextune/data/farm.hpp>
#include <flextune/data/generate.hpp>

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

namespace flextune::farm {

/// True when this process was started by an MPI launcher (mpirun, srun with PMIx): the
/// environment names a rank. The CLI initialises MPI only then, so a plain run never
/// starts MPI's machinery.
bool launched_by_mpi();

/// MPI for this process, from construction (MPI_Init_thread; the farm's thread makes the
/// calls, so MPI_THREAD_SERIALIZED is required) to destruction (MPI_Finalize).
class MpiSession {
 public:
  MpiSession(int* argc, char*** argv);
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
  int rank() const { return rank_; }
  int size() const { return size_; }
  /// The ranks whose `value` is not rank 0's, in increasing order (empty: every rank has
  /// rank 0's). Collective: every rank calls it, and every rank gets the list. The CLI
  /// passes its command line, so that an MPMD launch (`mpirun -np 1 flextune dataset … :
  /// -np 2 flextune dataset --law pd …`) is refused instead of rows computed with another
  /// recipe than the file records, or ranks of two commands waiting on each other.
  std::vector<int> ranks_differing_from_rank0(const std::string& value) const;

 private:
  int rank_ = 0;
  int size_ = 1;
};

/// Chunk bounds of the farm, sized from the oracle's measured wall time per pattern t (the
/// workers report it with each chunk's results): at least kMinChunk_s / t patterns per
/// message while that many remain, so that a message's cost (~0.1 ms of CPU on both sides)
/// stays under 2 % of the chunk's work, and at most kMaxChunk_s / t (a chunk's rows reach
/// rank 0 together, and a checkpoint holds only rows that arrived). Before any results:
/// kMinChunk to kMaxChunk patterns. With the batch oracle's ~60 µs a run that is 84 to
/// 1 667 patterns; with a 3 ms oracle 4 to 34, the fixed bounds of before.
inline constexpr std::size_t kMinChunk = 4;
inline constexpr std::size_t kMaxChunk = 32;
inline constexpr double kMinChunk_s = 0.005;
inline constexpr double kMaxChunk_s = 0.1;
/// Chunks each worker holds at once (the one it evaluates and the next).
inline constexpr std::size_t kChunksAhead = 2;
/// Chunk size bound for `chunk_s` of work at `seconds_per_pattern` (≥ 1); `fallback` when
/// the latter is not known yet (≤ 0).
std::size_t chunk_bound(double chunk_s, double seconds_per_pattern, std::size_t fallback);

/// What rank 0's scheduling cost, for the benchmark's model of large rank counts.
struct FarmStats {
  std::size_t chunks = 0;    ///< chunks handed out (= result messages received)
  std::size_t patterns = 0;  ///< patterns in them
  /// CPU time of rank 0's farm thread handling messages (receive, deliver, take, send)
  double scheduling_cpu_s = 0;
  double polling_cpu_s = 0;  ///< and waiting for them (MPI_Iprobe and the sleeps)
  double serve_wall_s = 0;   ///< wall time inside serve()
};

/// Rank 0's side, on MPI_COMM_WORLD. Needs an MpiSession of size ≥ 2.
class MpiFarm final : public data::Farm {
 public:
  MpiFarm();
  /// Stops the workers (finish()) if not done yet.
  ~MpiFarm() override;
  void serve(data::ChunkQueue& queue, const data::GenerateOptions& options) override;
  std::size_t workers() const override { return workers_; }
  /// Tells every worker to return from serve_worker(). Idempotent.
  void finish();
  /// Summed over every serve() so far.
  const FarmStats& stats() const { return stats_; }

 private:
  std::size_t workers_ = 0;
  FarmStats stats_;
  bool finished_ = false;
};

/// What a worker's loop cost, by its thread's CPU time.
struct WorkerStats {
  std::size_t patterns = 0;
  double evaluating_cpu_s = 0;  ///< in the evaluator
  double messaging_cpu_s = 0;   ///< everything else: waiting (polling), decoding, encoding, sending
  /// Of messaging_cpu_s: waiting for a message (polling and its sleeps). It scales with the
  /// time a worker has nothing to do (before the first chunk, after the last, between
  /// runs), not with the evaluations.
  double waiting_cpu_s = 0;
};

/// A worker rank's loop: evaluates every chunk rank 0 sends with data::evaluate_chunk(
/// options, ...) until rank 0 says stop; returns the number of patterns evaluated. With
/// `options_error` non-empty (the rank could not build its options), every chunk is
/// answered with that error, so rank 0 reports it and stops the job cleanly.
/// `evaluator` (empty: data::evaluate_chunk) is the benchmark's stand-in for the oracle.
std::size_t serve_worker(const data::GenerateOptions& options, const std::string& options_error,
                         const data::ChunkEvaluator& evaluator = {}, WorkerStats* stats = nullptr);

}  // namespace flextune::farm
