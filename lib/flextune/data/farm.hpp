// Where a data set's oracle runs happen. generate() hands out chunks of pattern indices;
// whatever evaluates a chunk (this process's threads, MPI ranks, a batch oracle) takes
// chunks from a ChunkQueue and delivers one PatternResult per index. The rows are put in
// design-index order by the caller, so the file does not depend on who computed what.
#pragma once

#include <cstddef>
#include <exception>
#include <functional>
#include <string>
#include <vector>

namespace flextune::data {

struct GenerateOptions;

/// One oracle run as a data set row records it.
struct PatternResult {
  double criterion = 0;  ///< +inf when unstable, NaN when failed
  bool stable = false;
  /// The evaluation failed (its wall-clock limit passed, after every retry): neither stable
  /// nor unstable; stable is false, criterion NaN, reason "failed: ..." (kFailedPrefix).
  bool failed = false;
  std::string reason;  ///< why an unstable run ended or the evaluation failed; "" when stable
  std::vector<double> metrics;  ///< recorded_metrics() order; empty unless recorded
};

/// Runs the oracle on the design points of a chunk (physical units, one per index): the
/// one function every farm calls, so that a faster or batched oracle replaces it here.
/// Numerical trouble is a result (stable false, a reason); misuse throws.
std::vector<PatternResult> evaluate_chunk(const GenerateOptions& options,
                                          const std::vector<std::vector<double>>& points);

/// What evaluates a chunk: evaluate_chunk, or a stand-in (the benchmark's simulated
/// cluster replaces the oracle by a sleep of its measured time).
using ChunkEvaluator = std::function<std::vector<PatternResult>(
    const GenerateOptions& options, const std::vector<std::vector<double>>& points)>;

/// The chunk evaluated with `evaluator` (empty: evaluate_chunk), losing no row to a
/// failing one: when the chunk throws, its points are evaluated one at a time up to the
/// one that throws. Returns the results before the failure (all, when none) and sets
/// `*failure` to the exception (null when none). A failed evaluation (PatternResult::failed)
/// is re-run alone up to options.retries times; the first attempt that does not fail is
/// kept, else the last failure, its reason ending "(k attempts)" when retried.
std::vector<PatternResult> evaluate_keeping_rows(const GenerateOptions& options,
                                                 const ChunkEvaluator& evaluator,
                                                 const std::vector<std::vector<double>>& points,
                                                 std::exception_ptr* failure);

/// Guided self-scheduling: a worker asking for work gets ceil(remaining / (k · workers))
/// indices, at least `min_chunk` (and at most what remains): large chunks while much is
/// left (few messages), small ones at the end (every worker finishes at about one time).
std::size_t guided_chunk_size(std::size_t remaining, std::size_t workers, std::size_t min_chunk,
                              std::size_t k = 2);

/// The work of a run as a farm sees it. Thread-safe.
class ChunkQueue {
 public:
  virtual ~ChunkQueue() = default;
  /// Up to `max_size` indices not handed out yet (then no one else gets them); empty when
  /// none are left or the run is stopping.
  virtual std::vector<std::size_t> take(std::size_t max_size) = 0;
  /// Indices not handed out yet.
  virtual std::size_t remaining() const = 0;
  /// The design point of an index (physical units).
  virtual const std::vector<double>& point(std::size_t index) const = 0;
  /// The results of indices taken from here (results[k] for indices[k]); `worker` is who
  /// computed them (0: this process's threads, r: MPI rank r), for the per-rank counts.
  /// A chunk at once: one lock and one wake-up of the coordinator, not one per row.
  virtual void deliver(const std::vector<std::size_t>& indices, std::vector<PatternResult> results,
                       std::size_t worker) = 0;
  /// True once the run stops early (a failure, or the progress callback said so).
  virtual bool stopping() const = 0;
};

/// Evaluators beside this process's threads (MPI ranks; see farm/mpi_farm.hpp).
class Farm {
 public:
  virtual ~Farm() = default;
  /// Evaluates chunks taken from `queue` on the farm's workers until the queue is empty
  /// (or stopping) and every chunk handed out is delivered; runs on a thread of its own
  /// while this process's threads evaluate too. Throws when a worker fails (the run then
  /// stops, and its last checkpoint is written).
  virtual void serve(ChunkQueue& queue, const GenerateOptions& options) = 0;
  /// Workers serve() evaluates on (remote ranks), for chunk sizes.
  virtual std::size_t workers() const = 0;
  /// 1 + workers(): the communicator size, this process being rank 0.
  std::size_t ranks() const { return 1 + workers(); }
};

}  // namespace flextune::data
