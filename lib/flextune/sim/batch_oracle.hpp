// The batch oracle: many independent runs (a sweep's grid, a data set's chunk, a robust
// sample set) advanced together, one run per lane of a pack of 8 doubles
// (util/lanes.hpp), each lane with its own plant, gains, θref, step size, signs held and
// kink crossings. A lane that finishes takes the next run at once, so lanes idle only at
// the end of the batch.
//
// Results are those of sim::simulate() bit for bit (every field but wall_time_s): a lane
// performs exactly the scalar run's operations (the same templated arithmetic, no FMA
// contraction, sim/fast_runner.hpp), and the rare steps — a crossing located on the
// interpolant and redone, a divergence bound — run on the scalar code itself for that lane.
// test_batch_oracle checks it on random tasks, saturated, diverging and mixed batches.
//
// Why (bench_simulation, docs/performance.md): the single run spends its time in small
// loops over 7 components and in the step control, which a pack of 8 runs fills; per run
// the batch costs a fraction of the single run's CPU (see the table there for N = 1…5).
#pragma once

#include <flextune/control/law.hpp>
#include <flextune/plant/arm.hpp>
#include <flextune/sim/simulator.hpp>

#include <span>
#include <vector>

namespace flextune::sim {

/// One run of a batch: what simulate() takes. Model and law are borrowed (not null) and
/// must outlive the call; several tasks may share them.
struct SimulationTask {
  const plant::ArmModel* model = nullptr;
  const control::ControlLaw* law = nullptr;
  SimulationOptions options;
};

/// The instruction set the lanes' arithmetic runs with. One build carries all three (GCC
/// target attributes on the kernel only; the rest of the library stays at the build's
/// target), chosen at run time; each gives the same bits. `baseline` is the build's own
/// (x86-64: SSE2, a pack in four 2-wide registers).
enum class BatchIsa { best, baseline, avx2, avx512 };
/// "best", "baseline", "avx2", "avx512".
const char* batch_isa_name(BatchIsa isa);
/// Whether this processor (and OS) runs it; best and baseline always.
bool batch_isa_supported(BatchIsa isa);
/// The widest supported.
BatchIsa best_batch_isa();

struct BatchOptions {
  /// Threads the lanes run on (each its own pack of lanes, taking runs from one queue);
  /// 0: std::thread::hardware_concurrency(). At most one per 8 runs are started.
  unsigned threads = 1;
  /// best: the widest this processor has. Another one it lacks is refused
  /// (std::invalid_argument); tests and benchmarks compare them.
  BatchIsa isa = BatchIsa::best;
};

/// Whether a task advances in the lanes: dop853 (the default) on a law of the fast path
/// (pd, mpid), criterion only (no secondary criteria, no §9 metrics, no trajectory), 1 to
/// 5 modes. simulate_batch runs any other task with simulate(), one at a time.
bool batchable(const SimulationTask& task);

/// results[i] = simulate(*tasks[i].model, *tasks[i].law, tasks[i].options), bit for bit,
/// but wall_time_s, which is the batch's wall time divided among its runs. Every task is
/// validated before any runs (misuse throws std::invalid_argument, as simulate() does);
/// divergence and solver failure are results.
std::vector<SimulationResult> simulate_batch(std::span<const SimulationTask> tasks,
                                             const BatchOptions& options = {});

}  // namespace flextune::sim
