// The arm's closed loop under pd/mpid with the law's signs held (sim/fast_oracle.hpp says
// why), written once for a double and for a pack of lanes (util/lanes.hpp) so that the
// single run and each lane of the batch oracle compute the same bits. Internal: included
// by sim/fast_runner.hpp and sim/batch_kernel.hpp only.
#pragma once

#include <flextune/util/lanes.hpp>

#include <array>
#include <cstddef>

namespace flextune::sim::fast::detail {

// Switching functions, each with a sign held over a step.
enum Switch { kDelta = 0, kError, kBelowUpper, kAboveLower, kSwitchCount };

/// The plant and law of one run (T = double) or of each lane (T = lanes::Doubles):
/// −M⁻¹K, −M⁻¹D, M⁻¹e₀·ku, the tip shape φ(1), gains, θref and u_max.
template <int dof, class T>
struct ArmLaw {
  T a[dof][dof]{}, b[dof][dof]{}, input[dof]{}, phi[dof]{};
  T kp{}, kd{}, kvc{}, theta_ref{}, u_max{};
};

/// δ = φ(1)ᵀq.
template <int dof, class T, std::size_t S>
[[gnu::always_inline]] inline T tip_deflection(const ArmLaw<dof, T>& p, const std::array<T, S>& y) {
  T d{};
  for (int i = 0; i < dof - 1; ++i) d += p.phi[i] * y[1 + i];
  return d;
}

/// The law with σδ held, before saturation.
template <int dof, class T, std::size_t S>
[[gnu::always_inline]] inline T linear_command(const ArmLaw<dof, T>& p, const T& sign_delta,
                                               const std::array<T, S>& y) {
  T d{}, dd{};
  for (int i = 0; i < dof - 1; ++i) {
    d += p.phi[i] * y[1 + i];
    dd += p.phi[i] * y[dof + 1 + i];
  }
  return p.kp * (p.theta_ref - y[0]) - p.kd * y[dof] + p.kvc * sign_delta * d * dd;
}

/// The closed loop's right-hand side with the signs held (sign[kDelta] for |δ|, the
/// saturation regime, sign[kError] for |e| in ∫t|e|); sets `mismatch` where a sign held
/// disagrees with the state (a crossing inside the step). B: bool, or a lane mask.
template <int dof, int Q, class T, class B, std::size_t S>
[[gnu::always_inline]] inline void arm_rhs(const ArmLaw<dof, T>& p, const T* sign,
                                           const B& active_delta, const B& active_saturation,
                                           const T& t, const std::array<T, S>& y,
                                           std::array<T, S>& y_dot, B& mismatch) {
  constexpr int n = dof;
  T d{}, dd{};
  for (int i = 0; i < n - 1; ++i) {
    d += p.phi[i] * y[1 + i];
    dd += p.phi[i] * y[n + 1 + i];
  }
  const T e = p.theta_ref - y[0];
  T u = p.kp * e - p.kd * y[n] + p.kvc * sign[kDelta] * d * dd;
  mismatch = mismatch | (active_delta & (d * sign[kDelta] < 0.0));
  if constexpr (Q > 1) mismatch = mismatch | (e * sign[kError] < 0.0);
  mismatch = mismatch | (active_saturation & (((p.u_max - u) * sign[kBelowUpper] < 0.0) |
                                              ((u + p.u_max) * sign[kAboveLower] < 0.0)));
  u = lanes::select(sign[kBelowUpper] < 0.0, p.u_max,
                    lanes::select(sign[kAboveLower] < 0.0, -p.u_max, u));
  for (int r = 0; r < n; ++r) {
    y_dot[r] = y[n + r];
    T acc = p.input[r] * u;
    for (int c = 0; c < n; ++c) acc += p.a[r][c] * y[c] + p.b[r][c] * y[n + c];
    y_dot[n + r] = acc;
  }
  const T d2 = d * d;
  y_dot[2 * n] = d2 - y[2 * n];
  if constexpr (Q > 1) {
    y_dot[2 * n + 1] = d2;
    y_dot[2 * n + 2] = t * d2;
    y_dot[2 * n + 3] = e * e;
    y_dot[2 * n + 4] = t * sign[kError] * e;
  }
}

// dof = N + 1 coordinates, Q = 1 or 5 quadratures: S = 2·dof + Q components.
}  // namespace flextune::sim::fast::detail
