// The fast oracle's integration of one run (sim/fast_oracle.hpp says what and why): the
// scalar Runner, which the batch oracle (sim/batch_oracle.cpp) also uses, per lane, for the
// rare steps (a kink crossing located and redone, a divergence bound). Its right-hand side
// is sim/arm_law.hpp's, shared with the batch's lanes. Internal: included by those two
// files only.
#pragma once

#include <flextune/sim/arm_law.hpp>
#include <flextune/sim/deadline.hpp>
#include <flextune/sim/fast_oracle.hpp>
#include <flextune/sim/simulator.hpp>
#include <flextune/util/dop853.hpp>
#include <flextune/util/lanes.hpp>

#include <Eigen/Dense>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace flextune::sim::fast::detail {

namespace rk = ode::dop853;

/// A logged run's storage, kept per thread from one run to the next: allocating and
/// freeing its ~100 kB in every run made glibc give the heap's top back (brk, then a TLB
/// flush) each time, 11 % of the metrics run's time. A run that starts while the thread's
/// storage is in use (a run inside another's callback) takes local storage.
struct StepLogStorage {
  std::vector<LoggedStep> steps;
  std::vector<double> replay;
  bool in_use = false;

  static StepLogStorage& acquire(bool logging, StepLogStorage& local) {
    static thread_local StepLogStorage shared;
    StepLogStorage& s = logging && !shared.in_use ? shared : local;
    s.steps.clear();
    s.replay.clear();
    s.in_use = true;
    return s;
  }
  struct Release {
    StepLogStorage& s;
    explicit Release(StepLogStorage& storage) : s(storage) {}
    Release(const Release&) = delete;
    Release& operator=(const Release&) = delete;
    ~Release() { s.in_use = false; }
  };
};

template <int dof, int Q>
class Runner {
 public:
  static constexpr int n = dof;
  static constexpr std::size_t S = 2 * dof + Q;
  using V = rk::Vec<S>;

  Runner(const plant::ArmModel& model, const control::Gains& g, const SimulationOptions& o)
      : max_error_(o.max_abs_error_rad),
        max_deflection_(o.max_abs_deflection_fraction_of_length * model.params.link_length_m) {
    p_.kp = g.kp_V_per_rad;
    p_.kd = g.kd_V_s_per_rad;
    p_.kvc = g.kvc_V_s_per_m2;
    p_.theta_ref = o.theta_ref_rad;
    p_.u_max = o.max_abs_command_V;
    const Eigen::LDLT<Eigen::MatrixXd> mass(model.mass);
    const Eigen::MatrixXd minv_k = mass.solve(model.stiffness);
    const Eigen::MatrixXd minv_d = mass.solve(model.damping);
    const Eigen::VectorXd minv_e0 = mass.solve(Eigen::VectorXd::Unit(n, 0));
    for (int r = 0; r < n; ++r) {
      for (int c = 0; c < n; ++c) {
        p_.a[r][c] = -minv_k(r, c);
        p_.b[r][c] = -minv_d(r, c);
      }
      p_.input[r] = minv_e0(r) * model.params.torque_gain_N_m_per_V;
    }
    for (int i = 0; i < n - 1; ++i) p_.phi[i] = model.tip_shape(i);
    active_[kDelta] = p_.kvc != 0;
    active_[kError] = Q > 1;
    active_[kBelowUpper] = active_[kAboveLower] = std::isfinite(p_.u_max);
    const double move = std::max(std::fabs(p_.theta_ref), 1e-2);
    for (int i = 0; i < 2 * n; ++i) atol_[i] = o.integrator.absolute_tolerance * move;
    // No step longer than a quarter radian of the slowest flexible mode: with N = 1 the
    // controller otherwise takes 85 ms steps (0.85 rad of the 10 rad/s mode) and the
    // criterion's error reached 5e-5 at these tolerances (1e-3 on random tasks); with the
    // cap 5e-9 worst. With N ≥ 2 the faster modes keep the steps shorter anyway.
    h_max_ = kStepPerSlowestMode_rad / model.clamped_hub_frequencies_rad_s[0];
    omega_max_ = model.clamped_hub_frequencies_rad_s[model.modes() - 1];
    rtol_ = o.integrator.relative_tolerance;
  }

  double delta(const V& y) const { return tip_deflection<dof>(p_, y); }

  // The law with σδ held (the command before saturation).
  double u_linear(const V& y) const { return linear_command<dof>(p_, sign_[kDelta], y); }

  // Bounds over a step of θ, |u| and |δ| from the cubic Hermite interpolant of each (its
  // values and slopes at the step's ends), with the cubic's two higher terms counted twice
  // as a margin for the 7th-order interpolant's remaining ones (those are of higher order
  // in h, far smaller), and 1e-12 of the values for rounding. u is the law with σδ held
  // (the sign the step was taken with, that of δ throughout it): kp·e − kd·θ̇ + kvc·σδ·δδ̇,
  // its slope −kp·θ̇ − kd·θ̈ + kvc·σδ·(δ̇² + δδ̈). Bounding u itself instead of summing
  // bounds of its terms (kp·|e|max + kd·|θ̇|max + ...) made 4 steps of the default task's
  // run candidates for the peak of |u| instead of 62.
  StepBounds bounds(double h, const V& y0, const V& y1, const V& f0, const V& f1) const {
    auto range = [&](double a0, double a1, double d0, double d1, double& lo, double& hi) {
      const double r1 = a1 - a0, r2 = h * d0 - r1, r3 = r1 - h * d1 - r2;
      const double spread =
          2.0 * (std::fabs(r2) + std::fabs(r3)) + 1e-12 * (std::fabs(a0) + std::fabs(a1));
      lo = std::min(a0, a1) - spread;
      hi = std::max(a0, a1) + spread;
    };
    auto magnitude = [&](double a0, double a1, double d0, double d1) {
      double lo, hi;
      range(a0, a1, d0, d1, lo, hi);
      return std::max(std::fabs(lo), std::fabs(hi));
    };
    StepBounds b;
    range(y0[0], y1[0], f0[0], f1[0], b.theta_lo_rad, b.theta_hi_rad);
    // δ, δ̇ (= φ·q̇, the slope of δ) and δ̈ at both ends.
    double d0 = 0, d1 = 0, dd0 = 0, dd1 = 0, ddd0 = 0, ddd1 = 0;
    for (int i = 0; i < n - 1; ++i) {
      d0 += p_.phi[i] * y0[1 + i];
      d1 += p_.phi[i] * y1[1 + i];
      dd0 += p_.phi[i] * y0[n + 1 + i];
      dd1 += p_.phi[i] * y1[n + 1 + i];
      ddd0 += p_.phi[i] * f0[n + 1 + i];
      ddd1 += p_.phi[i] * f1[n + 1 + i];
    }
    b.abs_delta_hi_m = magnitude(d0, d1, dd0, dd1);
    const double kvc = p_.kvc * sign_[kDelta];
    const double u0 = p_.kp * (p_.theta_ref - y0[0]) - p_.kd * y0[n] + kvc * d0 * dd0;
    const double u1 = p_.kp * (p_.theta_ref - y1[0]) - p_.kd * y1[n] + kvc * d1 * dd1;
    const double du0 = -p_.kp * y0[n] - p_.kd * f0[n] + kvc * (dd0 * dd0 + d0 * ddd0);
    const double du1 = -p_.kp * y1[n] - p_.kd * f1[n] + kvc * (dd1 * dd1 + d1 * ddd1);
    b.abs_u_hi_V = std::min(p_.u_max, magnitude(u0, u1, du0, du1));
    return b;
  }

  // Bounds over a step from its 7th-order interpolant itself, for the steps in which the
  // fastest mode turns more than kStiffTurn_rad (h·ω_max): there the interpolant between
  // the ends can swing far beyond what the ends show (a step of 9.7 ms at N = 5, ω_max·h =
  // 16: |u| 257 V on the interpolant, 6–9 V at its ends), and the bounds above missed it.
  // Each term s^a·(1 − s)^b of the interpolant (dop853.hpp, Dense) counted at its largest
  // value on [0, 1]; 1e-12 of the coefficients for rounding.
  StepBounds bounds(const rk::Dense<S>& dense) const {
    static constexpr double kTermMax[8] = {0,      0,        0.25,     4.0 / 27 + 1e-15,
                                           0.0625, 0.034561, 0.015625, 0.0083934};
    auto range = [&](const double* c, double& lo, double& hi) {
      double e = 1e-12 * (std::fabs(c[0]) + std::fabs(c[1]));
      for (int k = 2; k < 8; ++k) e += (kTermMax[k] + 1e-12) * std::fabs(c[k]);
      lo = std::min(c[0], c[0] + c[1]) - e;
      hi = std::max(c[0], c[0] + c[1]) + e;
    };
    auto magnitude = [&](const double* c) {
      double lo, hi;
      range(c, lo, hi);
      return std::max(std::fabs(lo), std::fabs(hi));
    };
    double theta[8], delta[8], delta_dot[8], linear[8];
    for (int k = 0; k < 8; ++k) {
      const auto& r = dense.r[k];
      theta[k] = r[0];
      delta[k] = delta_dot[k] = 0;
      for (int i = 0; i < n - 1; ++i) {
        delta[k] += p_.phi[i] * r[1 + i];
        delta_dot[k] += p_.phi[i] * r[n + 1 + i];
      }
      linear[k] = -p_.kp * r[0] - p_.kd * r[n];
    }
    linear[0] += p_.kp * p_.theta_ref;
    StepBounds b;
    range(theta, b.theta_lo_rad, b.theta_hi_rad);
    b.abs_delta_hi_m = magnitude(delta);
    b.abs_u_hi_V = std::min(
        p_.u_max, magnitude(linear) + std::fabs(p_.kvc) * b.abs_delta_hi_m * magnitude(delta_dot));
    return b;
  }

  double switching(int which, const V& y) const {
    switch (which) {
      case kDelta:
        return delta(y);
      case kError:
        return p_.theta_ref - y[0];
      case kBelowUpper:
        return p_.u_max - u_linear(y);
      default:
        return u_linear(y) + p_.u_max;
    }
  }

  void rhs(double t, const V& y, V& y_dot) {
    ++rhs_count_;
    arm_rhs<dof, Q>(p_, sign_, active_[kDelta], active_[kBelowUpper], t, y, y_dot, stage_mismatch_);
  }

  /// The components [first, second) of y that locate_event() reads with these outputs: q
  /// alone when δ is the one function to locate (the usual crossing), else all of them; so
  /// a caller may build the interpolant for those only (the batch oracle does).
  std::pair<std::size_t, std::size_t> located_components(bool error_out,
                                                         bool deflection_out) const {
    const bool delta_only = !error_out && !deflection_out && !active_[kError] &&
                            !active_[kBelowUpper] && !active_[kAboveLower];
    return delta_only ? std::pair<std::size_t, std::size_t>{1, n}
                      : std::pair<std::size_t, std::size_t>{0, S};
  }

  /// The earliest event of a step [t, t + h] whose end showed one, on its interpolant:
  /// a switching function's crossing (its id) or a divergence bound (kSwitchCount for the
  /// error, kSwitchCount + 1 for the deflection), at `earliest`·h; −1 when none shows.
  int locate_event(double t, double h, const rk::Dense<S>& dense, bool error_out,
                   bool deflection_out, double& earliest) const {
    V y_at{};
    earliest = 2.0;  // as a fraction of h; > 1: none
    int event = -1;
    auto locate = [&](auto&& g, int id) {
      // The first sign change among 16 samples of the interpolant (a step may hold two
      // crossings that leave the end sign as it was), then Illinois within it.
      double a = 0, b = 0, ga = g(0.0), gb = ga;
      if (ga == 0) return;
      for (int k = 1; k <= kSamples; ++k) {
        b = static_cast<double>(k) / kSamples;
        gb = g(b);
        if (ga * gb < 0) break;
        a = b;
        ga = gb;
      }
      if (!(ga * gb < 0)) return;
      int side = 0;  // Illinois: halve the stale end's value
      for (int it = 0; it < 60 && (b - a) * h > 1e-13 * (t + h); ++it) {
        double m = b - gb * (b - a) / (gb - ga);
        if (!(m > a && m < b)) m = 0.5 * (a + b);
        const double gm = g(m);
        if (gm == 0) {
          a = b = m;
          break;
        }
        if ((gm < 0) == (ga < 0)) {
          a = m;
          ga = gm;
          if (side == -1) gb *= 0.5;
          side = -1;
        } else {
          b = m;
          gb = gm;
          if (side == 1) ga *= 0.5;
          side = 1;
        }
      }
      if (b < earliest) {
        earliest = b;
        event = id;
      }
    };
    // Only the components a function reads: δ = φ·q reads q (1 … n−1), e reads θ, the
    // saturation regimes u (every coordinate and rate). Sampling the interpolant was most
    // of the batch oracle's rare steps (perf: 22 % of BM_Batch/2/400; docs/performance.md).
    auto at = [&](double s, std::size_t begin, std::size_t end) -> const V& {
      dense.at(t + s * h, y_at, begin, end);
      return y_at;
    };
    constexpr std::size_t q_end = n, rates_end = 2 * n;
    for (int j = 0; j < kSwitchCount; ++j) {
      if (!active_[j]) continue;
      const std::size_t begin = j == kDelta ? 1 : 0;
      const std::size_t end = j == kDelta ? q_end : j == kError ? 1 : rates_end;
      locate([&](double s) { return switching(j, at(s, begin, end)); }, j);
    }
    if (error_out) {
      locate([&](double s) { return max_error_ - std::fabs(p_.theta_ref - at(s, 0, 1)[0]); },
             kSwitchCount);
    }
    if (deflection_out) {
      locate([&](double s) { return max_deflection_ - std::fabs(delta(at(s, 1, q_end))); },
             kSwitchCount + 1);
    }
    return event;
  }

  Outcome run(const std::vector<double>& initial, const SimulationOptions& o,
              const Observation* obs) {
    const double t_final = o.t_final_s;
    const long max_steps = o.integrator.max_steps;
    V y{};
    for (int i = 0; i < 2 * n; ++i) y[i] = initial[i];
    for (int j = 0; j < kSwitchCount; ++j) {
      if (active_[j]) sign_[j] = switching(j, y) < 0 ? -1.0 : 1.0;
    }
    auto f = [this](double t, const V& z, V& dz) { rhs(t, z, dz); };

    Outcome out;
    rk::Stages<S> st;
    rk::Dense<S> dense;
    V y_new, err5, err3, y_obs;
    double t = 0;
    rhs(t, y, st.k[0]);
    // A first step well below the fastest mode's period; the controller grows it 6× a step.
    double h = std::min(1e-4, t_final);
    bool rejected_last = false;
    rk::Controller<> controller;
    controller.beta = kControllerBeta;
    int flips_here = 0;  // sign corrections at the same step start (guards a flip-flop)

    // Logged runs (Observation::logged_steps): each accepted step's public record, and
    // what recomputing it takes in `replay` (per step: h, the signs held, the start state;
    // its end state is the next step's start, or the final state).
    constexpr std::size_t kReplay = 1 + kSwitchCount + S;
    const bool logging = obs != nullptr && obs->logged_steps;
    StepLogStorage local;
    StepLogStorage& storage = StepLogStorage::acquire(logging, local);
    const StepLogStorage::Release release(storage);
    std::vector<LoggedStep>& log = storage.steps;
    std::vector<double>& replay = storage.replay;
    auto log_step = [&](double t0, double h_step, const V& y_end, double t_stop, bool dense_ready) {
      StepBounds b;
      if (h_step * omega_max_ > kStiffTurn_rad) {
        if (!dense_ready) rk::dense(f, t0, h_step, y, y_end, st, dense);
        b = bounds(dense);
      } else {
        b = bounds(h_step, y, y_end, st.k[0], st.k[12]);
      }
      log.push_back({t0, t0 + h_step, t_stop, b});
      replay.resize(replay.size() + kReplay);
      double* r = &replay[replay.size() - kReplay];
      r[0] = h_step;
      for (int j = 0; j < kSwitchCount; ++j) r[1 + j] = sign_[j];
      for (std::size_t i = 0; i < S; ++i) r[1 + kSwitchCount + i] = y[i];
    };
    // Observes the grid times in (t, t_step_end] (t_step_end inclusive when `last`).
    auto observe_step = [&](double t0, double h_step, const V& y_end, bool dense_ready) {
      if (obs == nullptr) return dense_ready;
      if (logging) {
        log_step(t0, h_step, y_end, std::numeric_limits<double>::infinity(), dense_ready);
        return dense_ready;
      }
      const double t_end = t0 + h_step;
      const double eps = 1e-9 * t_final;
      while (true) {
        const double target = obs->next_time();
        if (!(target <= t_end + eps)) break;
        if (target >= t_end - eps) {
          obs->observe(t_end, y_end.data());
        } else {
          if (!dense_ready) {
            rk::dense(f, t0, h_step, y, y_end, st, dense);
            dense_ready = true;
          }
          dense.at(target, y_obs);
          obs->observe(target, y_obs.data());
        }
      }
      return dense_ready;
    };

    Deadline deadline(o.wall_time_limit_s);
    while (t < t_final) {
      // Every pass, rejected steps and redone ones included: a run that only rejects
      // is still bounded.
      if (deadline.passed()) {
        out.stable = false;
        out.time_limit = true;
        out.stop_reason = deadline.reason(t, t_final);
        break;
      }
      if (out.steps >= max_steps) {
        out.stable = false;
        out.solver_failure = true;
        out.stop_reason =
            "dop853: more than max_steps = " + std::to_string(max_steps) + " steps before t_final";
        break;
      }
      if (h > h_max_) h = h_max_;
      bool last = false;
      if (t + h >= t_final - 1e-12 * t_final) {
        h = t_final - t;
        last = true;
      }
      stage_mismatch_ = false;
      rk::step(f, t, h, y, st, y_new, err5, err3);
      const double err = rk::error_norm(h, 2 * n, y, y_new, err5, err3, atol_.data(), 1.0, rtol_);
      if (!(err <= 1.0)) {
        // Rejected (NaN included: a non-finite stage shrinks the step, as SUNDIALS retries).
        h *= rk::Controller<>::rejected(err);
        rejected_last = true;
        ++out.rejected_steps;
        if (h < 1e-14 * std::max(1.0, t)) {
          out.stable = false;
          out.solver_failure = true;
          out.stop_reason = "dop853: step size underflow at t = " + std::to_string(t) + " s";
          break;
        }
        continue;
      }
      const double h_next = h * controller.accepted(err, rejected_last);

      // Which event, if any, happened in the step: a divergence bound, or a switching
      // function whose sign differs at the end from the one held.
      bool nonfinite = false;
      for (int i = 0; i < 2 * n; ++i) nonfinite = nonfinite || !std::isfinite(y_new[i]);
      if (nonfinite) {
        out.stable = false;
        out.stop_reason = "the state became non-finite";
        t += h;
        y = y_new;
        break;
      }
      const bool error_out = std::fabs(p_.theta_ref - y_new[0]) > max_error_;
      const bool deflection_out = std::fabs(delta(y_new)) > max_deflection_;
      int switched = -1;     // a switching function that crossed zero inside the step
      int wrong_start = -1;  // one whose held sign was wrong from the step's start
      for (int j = 0; j < kSwitchCount; ++j) {
        if (!active_[j]) continue;
        const double g1 = switching(j, y_new);
        if (g1 == 0 || (g1 < 0) == (sign_[j] < 0)) continue;
        const double g0 = switching(j, y);
        if (g0 == 0 || (g0 < 0) == (g1 < 0)) {
          wrong_start = j;
        } else if (switched < 0) {
          switched = j;
        } else {
          switched = kSwitchCount;  // several: decided below by the earliest root
        }
      }
      if (wrong_start >= 0 && flips_here < 4) {
        // δ = 0 at the start (t = 0, or just after a crossing): the sign held must be the
        // one the step sees. Flip and redo from the same start, same h.
        sign_[wrong_start] = -sign_[wrong_start];
        ++flips_here;
        rhs(t, y, st.k[0]);
        continue;
      }
      // A stage that saw a switching function with the other sign: a crossing (perhaps two,
      // back and forth) inside the step although the end sign is the held one.
      if (switched < 0 && stage_mismatch_) switched = kSwitchCount;
      if (!error_out && !deflection_out && switched < 0) {
        rhs(t + h, y_new, st.k[12]);
        observe_step(t, h, y_new, false);
        t = last ? t_final : t + h;
        y = y_new;
        st.k[0] = st.k[12];
        ++out.steps;
        flips_here = 0;
        rejected_last = false;
        h = h_next;
        continue;
      }

      // Locate the earliest event on the step's interpolant.
      rhs(t + h, y_new, st.k[12]);
      rk::dense(f, t, h, y, y_new, st, dense);
      double earliest = 2.0;
      const int event = locate_event(t, h, dense, error_out, deflection_out, earliest);
      if (event < 0) {
        // The interpolant shows no sign change (a crossing within rounding): take the step.
        observe_step(t, h, y_new, true);
        t = last ? t_final : t + h;
        y = y_new;
        st.k[0] = st.k[12];
        ++out.steps;
        rejected_last = false;
        h = h_next;
        continue;
      }
      if (event >= kSwitchCount) {
        const double t_cross = t + earliest * h;
        // Observe the grid up to the crossing, then end there.
        const rk::Dense<S> step_dense = dense;
        if (logging) {
          log_step(t, h, y_new, t_cross, true);
        } else if (obs != nullptr) {
          while (obs->next_time() < t_cross) {
            const double target = obs->next_time();
            step_dense.at(target, y_obs);
            obs->observe(target, y_obs.data());
          }
        }
        step_dense.at(t_cross, y);
        t = t_cross;
        out.stable = false;
        out.stop_reason = event == kSwitchCount ? "|theta - theta_ref| exceeded its bound"
                                                : "|tip deflection| exceeded its bound";
        break;
      }
      // Redo the step to end just past the crossing, with the sign still held; flip there.
      const double h_cross = earliest * h;
      const bool cross_last = last && earliest >= 1.0;
      rk::step(f, t, h_cross, y, st, y_new, err5, err3);
      if (obs != nullptr) {
        rhs(t + h_cross, y_new, st.k[12]);
        observe_step(t, h_cross, y_new, false);
      }
      t = cross_last ? t_final : t + h_cross;
      y = y_new;
      sign_[event] = -sign_[event];
      rhs(t, y, st.k[0]);
      ++out.steps;
      ++out.kink_crossings;
      flips_here = 0;
      rejected_last = false;
      // The step was accepted at h: it is the controller's proposal for the next one.
    }

    if (logging) {
      // The log's states: a step is recomputed from its start with the signs it was taken
      // with (the same arithmetic as in the run); the last one asked for is kept.
      std::size_t built = log.size();
      V y0;
      StepStates states;
      states.end_state = [&](std::size_t i) -> const double* {
        return i + 1 < log.size() ? &replay[(i + 1) * kReplay + 1 + kSwitchCount] : y.data();
      };
      states.interpolant = [&](std::size_t i, double t_s) -> const double* {
        if (built != i) {
          const double* r = &replay[i * kReplay];
          const double t0 = log[i].t0_s, h_step = r[0];
          for (int j = 0; j < kSwitchCount; ++j) sign_[j] = r[1 + j];
          std::copy(r + 1 + kSwitchCount, r + kReplay, y0.begin());
          rhs(t0, y0, st.k[0]);
          rk::step(f, t0, h_step, y0, st, y_new, err5, err3);
          rhs(t0 + h_step, y_new, st.k[12]);
          rk::dense(f, t0, h_step, y0, y_new, st, dense);
          built = i;
        }
        dense.at(t_s, y_obs);
        return y_obs.data();
      };
      obs->logged_steps(log, states);
    }

    out.t_end_s = t;
    out.state.assign(y.begin(), y.begin() + 2 * n);
    out.integrals.assign(Q, 0.0);
    const double weight = std::exp(t);
    out.integrals[0] = weight * y[2 * n];
    for (int i = 1; i < Q; ++i) out.integrals[i] = y[2 * n + i];
    out.rhs_evaluations = rhs_count_;
    return out;
  }

  // Public: the batch oracle (sim/batch_oracle.cpp) keeps one Runner per lane for the
  // rare paths (crossings, divergence), on the lane's own data.
  ArmLaw<dof, double> p_;
  double max_error_, max_deflection_;
  std::array<double, 2 * dof> atol_{};
  double h_max_ = 1e9;
  double omega_max_ = 0;
  double rtol_ = 1e-8;
  bool active_[kSwitchCount] = {};
  double sign_[kSwitchCount] = {1, 1, 1, 1};
  long rhs_count_ = 0;
  bool stage_mismatch_ = false;
  static constexpr int kSamples = 16;
  // PI control: the steps are limited by the stability of the fastest mode, where the
  // plain controller oscillates (25–35 % of the steps rejected); seed 1, N = 2: β = 0.06
  // gave a worst error of 8.8e-8 at 8 800 evaluations, β = 0 2.4e-7 at 8 000.
  static constexpr double kControllerBeta = 0.06;
  static constexpr double kStepPerSlowestMode_rad = 0.25;
  // Measured on 1 300 random runs (test_fast_metrics' variants, seeds 100-109 added): the
  // end-value bounds let a metric differ from every grid point's in 1 run (N = 5) at any
  // threshold above 8 rad, in none at 6 or 4; 6 leaves N = 1, 2 on the cheap bounds
  // (ω_max·h ≤ 3.6 with the step cap).
  static constexpr double kStiffTurn_rad = 6.0;
};

}  // namespace flextune::sim::fast::detail
