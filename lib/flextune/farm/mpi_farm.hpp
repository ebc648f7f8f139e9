// The MPI evaluation farm (optional component, FLEXTUNE_WITH_MPI; library flextune_mpi):
// rank 0 runs generate() as usual, with an MpiFarm beside its threads, and alone reads and
// writes files; ranks 1 … P-1 run serve_worker(), which evaluates the chunks rank 0 sends.
//
// Scheduling is dynamic (self-scheduling): each worker gets a chunk of
// data::guided_chunk_size(remaining, P, kMinChunk) indices, capped at kMaxChunk, and the
// next one when it sends back its results, so a slow rank simply takes fewer chunks. The
// results are rows by design index, so the file does not depend on P or the schedule.
//
// A rank that dies ends the job (Open MPI 4 has no fault tolerance): rank 0's last
// checkpoint stays, and the rerun resumes from it without recomputing its rows.
#pragma once

#include <flextune/data/farm.hpp>
#include <flextune/data/generate.hpp>

#include <cstddef>
#include <memory>
#include <string>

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

 private:
  int rank_ = 0;
  int size_ = 1;
};

/// Chunk bounds of the farm: at least kMinChunk patterns per message while that many
/// remain (a message costs about as much as a few µs; an oracle run, milliseconds), at
/// most kMaxChunk (a chunk's rows reach rank 0 together, and a checkpoint holds only rows
/// that arrived).
inline constexpr std::size_t kMinChunk = 4;
inline constexpr std::size_t kMaxChunk = 32;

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
};

/// A worker rank's loop: evaluates every chunk rank 0 sends with data::evaluate_chunk(
/// options, ...) until rank 0 says stop; returns the number of patterns evaluated. With
/// `options_error` non-empty (the rank could not build its options), every chunk is
/// answered with that error, so rank 0 reports it and stops the job cleanly.
/// `evaluator` (empty: data::evaluate_chunk) is the benchmark's stand-in for the oracle.
std::size_t serve_worker(const data::GenerateOptions& options, const std::string& options_error,
                         const data::ChunkEvaluator& evaluator = {}, WorkerStats* stats = nullptr);

}  // namespace flextune::farm
