// A per-evaluation wall-clock limit (SimulationOptions::wall_time_limit_s), checked
// cooperatively by the integrators' loops: dop853 (sim/fast_runner.hpp), the batch
// oracle's lanes (sim/batch_oracle.cpp) and the SUNDIALS right-hand side
// (sim/arm_dynamics.cpp). A run that passes it ends as a *failure* (SimulationResult::failed),
// not as unstable: a hang says nothing about the closed loop.
//
// Why every kCheckEvery calls and not at each: the clock (steady_clock, the vDSO) costs
// ~20–25 ns, a dop853 step ~300 ns; one read per 256 steps is ~0.03 % of a run, and the
// counter and its branch per step are within the run-to-run noise (docs/scale-out.md has
// the measurement). 256 steps are ~0.1 ms of a run: the limit is honoured to that.
#pragma once

#include <flextune/util/number_text.hpp>

#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>

namespace flextune::sim {

class Deadline {
 public:
  static constexpr unsigned kCheckEvery = 256;

  /// None (never passes).
  Deadline() : Deadline(std::numeric_limits<double>::infinity()) {}
  /// Starts now; `limit_s` infinite: never passes (and never reads the clock).
  explicit Deadline(double limit_s) : limit_s_(limit_s), active_(std::isfinite(limit_s)) {
    if (active_) {
      at_ = std::chrono::steady_clock::now() +
            std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                std::chrono::duration<double>(limit_s));
    }
  }

  /// True once the limit has passed, as seen at one of every kCheckEvery calls (and from
  /// then on at every call).
  bool passed() {
    if (!active_) return false;
    if (passed_) return true;
    if (++calls_ < kCheckEvery) return false;
    calls_ = 0;
    passed_ = std::chrono::steady_clock::now() >= at_;
    return passed_;
  }
  bool has_passed() const { return passed_; }
  double limit_s() const { return limit_s_; }

  /// "wall-clock limit 2 s exceeded at t = 3.1 s of 10 s" (t: simulated time reached).
  std::string reason(double t_s, double t_final_s) const {
    std::ostringstream t;  // 4 digits: where the run stood, not a result
    t.precision(4);
    t << t_s;
    return "wall-clock limit " + util::number_text(limit_s_) + " s exceeded at t = " + t.str() +
           " s of " + util::number_text(t_final_s) + " s";
  }

 private:
  double limit_s_;
  bool active_;
  bool passed_ = false;
  unsigned calls_ = 0;
  std::chrono::steady_clock::time_point at_{};
};

}  // namespace flextune::sim
