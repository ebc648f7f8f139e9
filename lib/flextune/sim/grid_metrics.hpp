// The DESIGN §9 metrics of a logged dop853 run (fast::Observation::logged_steps), equal bit
// for bit to feeding every grid point to criterion::StepMetricsAccumulator, from the few
// grid points that can decide them. Internal: used by sim/simulator.cpp only.
//
// Why: observing the 10 001 grid points of a 10 s run through the law cost 2.7× the
// criterion-only run (N = 2: 0.73 against 0.27 ms), building an interpolant in every step
// and sampling it; the online skip of steps after the rise still left the ~2 800 points
// before settling. Each metric is decided by a few points, found from each step's bounds
// (fast::StepBounds, fast_runner.hpp: from its end values and slopes, or from its own
// interpolant where the fastest mode turns more than 6 rad in it), once the run has ended:
//  - the peaks of θ/θref, |u| and |δ|: branch and bound, the step with the highest bound
//    first, until no step left can exceed the peak found (a sample equal to it does not
//    change it);
//  - the rise: the first step, forward, whose bound reaches 10 % (90 %) of θref, and the
//    sample before its first one at that level;
//  - the settling time (the last grid point outside the band): backwards from the end,
//    past the steps whose bounds stay inside the band;
//  - the settling-bound excess (the largest |e| after the bound): branch and bound over
//    the steps that end after the bound, as for the peaks.
// A step is recomputed (16 evaluations) only when its grid points are needed; a grid point
// at a step's end is that step's end state, as in the run. Now 1.15× the criterion-only
// run at N = 2 (docs/performance.md, "Metrics"). The end-value bounds are margins, not
// proofs: test_fast_metrics checks the values against every grid point observed.
// The grid and the times the points are reported at are the runner's (fast_runner.hpp,
// observe_step): t_k = k·dt (t_final included), a point within 1e-9·t_final of a step's
// end is reported at that end, the step in which a run diverged has its points before the
// divergence only.
#pragma once

#include <flextune/criterion/step_metrics.hpp>
#include <flextune/sim/fast_oracle.hpp>

#include <functional>
#include <limits>
#include <vector>

namespace flextune::sim::detail {

struct GridSpec {
  double theta_ref_rad = 0;
  double band_fraction = 0.02;  ///< of |θref|
  double interval_s = 1e-3;     ///< dt
  double t_final_s = 10;
  double settling_bound_s = std::numeric_limits<double>::quiet_NaN();  ///< NaN: none
};

/// What a grid point contributes: θ, the command after saturation, δ.
struct GridSample {
  double theta_rad = 0, u_V = 0, delta_m = 0;
};

/// The metrics of the grid points of a logged run: t = 0 (`initial_state`), then those of
/// each step in `steps`, as StepMetricsAccumulator::finish() gives them for the same
/// points. `sample` turns a state into a point's values (the simulator's observation).
criterion::StepMetrics grid_metrics(
    const GridSpec& grid, const double* initial_state, const std::vector<fast::LoggedStep>& steps,
    const fast::StepStates& states,
    const std::function<GridSample(double t_s, const double* state)>& sample);

}  // namespace flextune::sim::detail
