// The batch oracle's arithmetic (sim/batch_oracle.cpp): the state of 8 runs, one per lane,
// and one iteration of all of them — a step each of its own size, its error and the step
// controller, what the step's end shows (a sign that changed, a bound, a non-finite
// state), and the common path applied (accepted with nothing to decide, or rejected). The
// rest (the decisions of the rare steps, loading and ending runs) is batch_oracle.cpp's.
//
// Compiled three times (batch_kernel_{baseline,avx2,avx512}.cpp), each under its own GCC
// target pragma, chosen at run time: a template defined under the build's target is
// lowered for it before it is inlined anywhere, and SSE2 has no 64-bit lane compare, so
// the packs' comparisons and selects came out lane by lane inside the AVX-512 code
// (measured: 134 against 112 µs a run with F alone, see docs/performance.md). The standard
// headers are included before the pragma, so only this arithmetic changes target; it is
// all inlined (always_inline), so no symbol of another target leaks into the library.
#pragma once

#include <flextune/sim/arm_law.hpp>
#include <flextune/util/dop853.hpp>
#include <flextune/util/lanes.hpp>

#include <array>
#include <cstddef>

namespace flextune::sim::fast::detail {

namespace rk = ode::dop853;
using lanes::Doubles;
using lanes::Mask;

template <int dof>
struct LaneState {
  static constexpr std::size_t S = 2 * dof + 1;
  using VD = std::array<Doubles, S>;
  ArmLaw<dof, Doubles> p;
  Doubles sign[kSwitchCount] = {};
  Mask active_delta{}, active_saturation{};
  std::array<Doubles, 2 * dof> atol{};
  Doubles rtol{}, h_max{}, t_final{}, max_error{}, max_deflection{};
  VD y{}, y_new{}, err5{}, err3{};
  rk::Stages<S, Doubles> st{};
  Doubles t{}, h{};
  rk::Controller<Doubles> controller;
  Mask rejected_last{}, last{};
  // Lanes with a run (busy), those of them taking an ordinary step (normal: not the redo
  // of a crossing), those whose run has a wall-clock limit (watch). Set by the lanes' code.
  Mask busy{}, normal{}, watch{};
  // Per run: accepted steps (all of them, the lanes' code counts the rare ones too) and
  // rejected ones, as doubles (exact far beyond any step budget), and the budget.
  Doubles steps{}, rejections{}, max_steps{};
  // Sign corrections at the same step start (Runner::run's flips_here): a plain step
  // clears them, the lanes' code counts them.
  Doubles flips{};
  // Per iteration, out: what the step showed, and the lanes that need their own code next
  // (attention): a redo, a step with something to decide, a run at its end, over its budget
  // or its step size, or with a clock to read. The others are ready for the next iteration.
  Mask accepted{}, plain{}, finite{}, error_out{}, deflection_out{}, mismatch{}, underflow{},
      attention{};
  Doubles h_next{};
};

// The right-hand side of every lane (the signs held, the stage mismatch recorded).
template <int dof>
struct LaneRhs {
  using VD = typename LaneState<dof>::VD;
  const LaneState<dof>& s;
  Mask& mismatch;
  [[gnu::always_inline]] void operator()(const Doubles& t, const VD& z, VD& dz) const {
    arm_rhs<dof, 1>(s.p, s.sign, s.active_delta, s.active_saturation, t, z, dz, mismatch);
  }
};

// The arithmetic of an iteration, all lanes at once: one step each, its error, the
// controller, what the step's end shows; and the common path (accepted with nothing to
// decide, or rejected) applied. Compiled for several instruction sets (below).
template <int dof>
[[gnu::always_inline]] inline void advance(LaneState<dof>& s) {
  constexpr int n = dof;
  constexpr std::size_t S = LaneState<dof>::S;
  Mask stage_mismatch{};
  const LaneRhs<dof> f{s, stage_mismatch};
  rk::step(f, s.t, s.h, s.y, s.st, s.y_new, s.err5, s.err3);
  s.mismatch = stage_mismatch;
  const Doubles err = rk::error_norm(s.h, 2 * n, s.y, s.y_new, s.err5, s.err3, s.atol.data(),
                                     Doubles{} + 1.0, s.rtol);
  Mask ignored{};
  LaneRhs<dof>{s, ignored}(s.t + s.h, s.y_new, s.st.k[12]);

  s.accepted = err <= 1.0;
  const Mask normal_accepted = s.normal & s.accepted;
  const Mask normal_rejected = s.normal & ~s.accepted;
  const Doubles err_old = s.controller.err_old;
  s.h_next = s.h * s.controller.accepted(err, s.rejected_last);
  s.controller.err_old = lanes::select(normal_accepted, s.controller.err_old, err_old);
  const Doubles h_rejected = s.h * rk::Controller<Doubles>::rejected(err);

  s.finite = ~Mask{};
  for (int i = 0; i < 2 * n; ++i) s.finite &= (s.y_new[i] - s.y_new[i]) == 0.0;
  s.error_out = lanes::abs(s.p.theta_ref - s.y_new[0]) > s.max_error;
  const Doubles d1 = tip_deflection<dof>(s.p, s.y_new);
  s.deflection_out = lanes::abs(d1) > s.max_deflection;
  const auto sign_changed = [](const Doubles& g, const Doubles& held) {
    return (g != 0.0) & ((g < 0.0) != (held < 0.0));
  };
  Mask changed = s.active_delta & sign_changed(d1, s.sign[kDelta]);
  const Doubles u = linear_command<dof>(s.p, s.sign[kDelta], s.y_new);
  changed |= s.active_saturation & (sign_changed(s.p.u_max - u, s.sign[kBelowUpper]) |
                                    sign_changed(u + s.p.u_max, s.sign[kAboveLower]));
  const Mask decide = ~s.finite | s.error_out | s.deflection_out | changed | s.mismatch;
  s.plain = normal_accepted & ~decide;

  s.t = lanes::select(s.plain, lanes::select(s.last, s.t_final, s.t + s.h), s.t);
  for (std::size_t i = 0; i < S; ++i) {
    s.y[i] = lanes::select(s.plain, s.y_new[i], s.y[i]);
    s.st.k[0][i] = lanes::select(s.plain, s.st.k[12][i], s.st.k[0][i]);
  }
  s.h = lanes::select(s.plain, s.h_next, lanes::select(normal_rejected, h_rejected, s.h));
  s.rejected_last =
      lanes::select(s.plain, Mask{}, lanes::select(normal_rejected, ~Mask{}, s.rejected_last));
  s.steps = lanes::select(s.plain, s.steps + 1.0, s.steps);
  s.rejections = lanes::select(normal_rejected, s.rejections + 1.0, s.rejections);
  s.flips = lanes::select(s.plain, Doubles{}, s.flips);

  // Runner::run's loop head for the lanes that took the common path (batch_oracle.cpp's
  // prepare() for one lane, the same operations): the step cap, the last step ending
  // exactly at t_final. Before it, a rejected step's size against underflow.
  s.underflow = normal_rejected & (s.h < 1e-14 * lanes::select(1.0 < s.t, s.t, Doubles{} + 1.0));
  const Mask common = s.plain | normal_rejected;
  const Doubles capped = lanes::select(s.h > s.h_max, s.h_max, s.h);
  const Mask last = s.t + capped >= s.t_final - 1e-12 * s.t_final;
  s.h = lanes::select(common, lanes::select(last, s.t_final - s.t, capped), s.h);
  s.last = lanes::select(common, last, s.last);
  const Mask ended = s.plain & ((s.t >= s.t_final) | (s.steps >= s.max_steps));
  s.attention = (s.busy & ~s.normal) | (normal_accepted & ~s.plain) | ended | s.underflow |
                (common & s.watch);
}

/// One iteration of the packs, per instruction set (batch_kernel_*.cpp).
#define FLEXTUNE_BATCH_KERNEL_DECLARE(isa) \
  void advance_##isa(LaneState<2>& s);     \
  void advance_##isa(LaneState<3>& s);     \
  void advance_##isa(LaneState<4>& s);     \
  void advance_##isa(LaneState<5>& s);     \
  void advance_##isa(LaneState<6>& s);
FLEXTUNE_BATCH_KERNEL_DECLARE(baseline)
FLEXTUNE_BATCH_KERNEL_DECLARE(avx2)
FLEXTUNE_BATCH_KERNEL_DECLARE(avx512)
#undef FLEXTUNE_BATCH_KERNEL_DECLARE

#define FLEXTUNE_BATCH_KERNEL_DEFINE(isa) \
  void advance_##isa(LaneState<2>& s) {   \
    advance(s);                           \
  }                                       \
  void advance_##isa(LaneState<3>& s) {   \
    advance(s);                           \
  }                                       \
  void advance_##isa(LaneState<4>& s) {   \
    advance(s);                           \
  }                                       \
  void advance_##isa(LaneState<5>& s) {   \
    advance(s);                           \
  }                                       \
  void advance_##isa(LaneState<6>& s) {   \
    advance(s);                           \
  }

}  // namespace flextune::sim::fast::detail
