#include <flextune/adaptive/adaptive_pid.hpp>
#include <flextune/util/number_text.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace flextune::adaptive {
namespace {

using util::number_text;

[[noreturn]] void bad_gain(const std::string& name, const std::string& value,
                           const std::string& rule) {
  throw std::invalid_argument("gains: " + name + " = " + value + " " + rule);
}

Eigen::VectorXd resolve_diagonal(const Eigen::VectorXd& v, double fallback, int m,
                                 const std::string& name) {
  Eigen::VectorXd d;
  if (v.size() == 0) {
    d = Eigen::VectorXd::Constant(m, fallback);
  } else if (v.size() == 1) {
    d = Eigen::VectorXd::Constant(m, v(0));
  } else if (v.size() == m) {
    d = v;
  } else {
    bad_gain(name, format_matrix(v.transpose()),
             "has " + std::to_string(v.size()) + " entries, expected 1 or " + std::to_string(m) +
                 " (one per output)");
  }
  for (Eigen::Index i = 0; i < m; ++i) {
    if (!std::isfinite(d(i)) || d(i) <= 0) {
      bad_gain(name, format_matrix(d.transpose()), "must have finite positive entries");
    }
  }
  return d;
}

Eigen::MatrixXd resolve_matrix(const Eigen::MatrixXd& g, double fallback, int m,
                               const std::string& name) {
  Eigen::MatrixXd full;
  if (g.size() == 0) {
    full = fallback * Eigen::MatrixXd::Identity(m, m);
  } else if (g.rows() == 1 && g.cols() == 1) {
    full = Eigen::MatrixXd::Zero(m, m);  // not g·I, which would print −0 off the diagonal
    full.diagonal().setConstant(g(0, 0));
  } else if (g.rows() == m && g.cols() == m) {
    full = g;
  } else {
    bad_gain(name, format_matrix(g),
             "is " + size_text(g) + ", expected a scalar or a " + std::to_string(m) + "x" +
                 std::to_string(m) + " matrix");
  }
  require_finite(full, name, "gains");
  return full;
}

void require_spd(const Eigen::MatrixXd& g, const std::string& name) {
  const double norm = g.norm();
  if (norm == 0.0 || (g - g.transpose()).norm() > 1e-12 * norm ||
      g.llt().info() != Eigen::Success) {
    bad_gain(name, format_matrix(g), "must be symmetric positive definite (or a positive scalar)");
  }
}

}  // namespace

AdaptiveGains AdaptiveGains::resolved(int m) const {
  if (m < 1)
    throw std::invalid_argument("gains: need at least one output, got " + std::to_string(m));
  AdaptiveGains g;
  if (!std::isfinite(gamma_I) || gamma_I <= 0) {
    bad_gain("gamma_I", number_text(gamma_I), "must be finite and positive");
  }
  g.gamma_I = gamma_I;
  g.H1 = resolve_diagonal(H1, 4.0, m, "H1");
  g.H2 = resolve_diagonal(H2, 2.0, m, "H2");
  g.K_P0 = resolve_matrix(K_P0, 1.0, m, "K_P0");
  const Eigen::MatrixXd sym = 0.5 * (g.K_P0 + g.K_P0.transpose());
  if (Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(sym, Eigen::EigenvaluesOnly)
          .eigenvalues()
          .minCoeff() < -1e-12 * std::max(1.0, sym.norm())) {
    bad_gain("K_P0", format_matrix(g.K_P0), "must be positive semidefinite (x^T K_P0 x >= 0)");
  }
  g.Gamma_P1 = resolve_matrix(Gamma_P1, 20.0, m, "Gamma_P1");
  g.Gamma_D1 = resolve_matrix(Gamma_D1, 20.0, m, "Gamma_D1");
  g.Gamma_P2 = resolve_matrix(Gamma_P2, 20.0, m, "Gamma_P2");
  g.Gamma_D2 = resolve_matrix(Gamma_D2, 20.0, m, "Gamma_D2");
  require_spd(g.Gamma_P1, "Gamma_P1");
  require_spd(g.Gamma_D1, "Gamma_D1");
  require_spd(g.Gamma_P2, "Gamma_P2");
  require_spd(g.Gamma_D2, "Gamma_D2");
  return g;
}

std::array<double, 4> GainMatrices::norms() const {
  return {K_P1.norm(), K_D1.norm(), K_P2.norm(), K_D2.norm()};
}

ode::Options AdaptiveOptions::default_integrator() {
  ode::Options o;
  o.method = ode::Method::cvode_adams;
  o.relative_tolerance = 1e-8;
  o.absolute_tolerance = {1e-10};
  o.max_steps = 100000;  // per sample interval (CVODE and ARKODE count per call)
  return o;
}

void AdaptiveOptions::validate() const {
  auto positive = [](double v, const char* name) {
    if (!std::isfinite(v) || v <= 0) {
      throw std::invalid_argument(std::string("adaptive options: ") + name + " = " +
                                  number_text(v) + " must be finite and positive");
    }
  };
  positive(t_final_s, "t_final_s");
  positive(sample_interval_s, "sample_interval_s");
  if (sample_interval_s > t_final_s) {
    // One sample at t = 0 and one at t_final would be all: not the interval asked for.
    throw std::invalid_argument(
        "adaptive options: sample_interval_s = " + number_text(sample_interval_s) +
        " s is longer than t_final_s = " + number_text(t_final_s) + " s");
  }
  positive(max_abs_error, "max_abs_error");
  positive(max_gain_norm, "max_gain_norm");
  positive(integrator.relative_tolerance, "integrator.relative_tolerance");
  for (double a : integrator.absolute_tolerance) positive(a, "integrator.absolute_tolerance");
  // In double: t_final_s / sample_interval_s may exceed any integer type (1e308 / 0.01).
  const double samples = std::ceil(t_final_s / sample_interval_s - 1e-9);
  if (!(samples <= static_cast<double>(max_samples))) {
    throw std::invalid_argument(
        "adaptive options: t_final_s / sample_interval_s = " + number_text(t_final_s) + " / " +
        number_text(sample_interval_s) + " = " + number_text(samples) +
        " samples: more than max_samples = " + std::to_string(max_samples) +
        " (lengthen sample_interval_s or shorten t_final_s)");
  }
  if (integrator.absolute_tolerance.size() != 1) {
    throw std::invalid_argument(
        "adaptive options: integrator.absolute_tolerance must hold one value (the closed-loop "
        "state layout is internal)");
  }
}

namespace {

// The closed loop as one ODE. State layout:
//   [ x (n) | x_M (n_M) | ∫e_y (m) | K_P1 | K_D1 | K_P2 | K_D2 (m×m each, column-major)
//     | quadrature (0 or 1) ]
class ClosedLoop final : public ode::System {
 public:
  struct Signals {
    Eigen::VectorXd y, y_M, y_M_dot, x_M_dot, e, e_dot, u, x_dot, s;
  };

  ClosedLoop(const LinearPlant& p, const ReferenceModel& r, const AdaptiveGains& g, ControlCase c,
             const AdaptiveOptions& o)
      : plant_(p), ref_(r), gains_(g), case_(c), options_(o) {
    n_ = p.states();
    n_m_ = r.states();
    m_ = p.outputs();
    has_quadrature_ = static_cast<bool>(o.quadrature);
    size_ = n_ + n_m_ + m_ + 4 * m_ * m_ + (has_quadrature_ ? 1 : 0);
    K_I0_ = gains_.gamma_I * gains_.H1.asDiagonal().toDenseMatrix();
    K_P0_ = c == ControlCase::A
                ? Eigen::MatrixXd(gains_.gamma_I * gains_.H2.asDiagonal().toDenseMatrix())
                : gains_.K_P0;
    CB_ = p.C * p.B;  // the rate sensor's model of itself; zero in Case A
  }

  int size() const override { return size_; }

  std::vector<double> initial_state() const {
    std::vector<double> y0(size_, 0.0);
    Eigen::Map<Eigen::VectorXd>(y0.data(), n_) = plant_.x0;
    Eigen::Map<Eigen::VectorXd>(y0.data() + n_, n_m_) = ref_.x_M0;
    return y0;
  }

  Eigen::Map<const Eigen::MatrixXd> gain(const double* y, int k) const {
    return Eigen::Map<const Eigen::MatrixXd>(y + n_ + n_m_ + m_ + k * m_ * m_, m_, m_);
  }
  GainMatrices gains(const double* y) const {
    return {gain(y, 0), gain(y, 1), gain(y, 2), gain(y, 3)};
  }
  Eigen::Map<const Eigen::VectorXd> x(const double* y) const {
    return Eigen::Map<const Eigen::VectorXd>(y, n_);
  }
  Eigen::Map<const Eigen::VectorXd> x_M(const double* y) const {
    return Eigen::Map<const Eigen::VectorXd>(y + n_, n_m_);
  }
  Eigen::Map<const Eigen::VectorXd> integral(const double* y) const {
    return Eigen::Map<const Eigen::VectorXd>(y + n_ + n_m_, m_);
  }
  double quadrature(const double* y) const { return has_quadrature_ ? y[size_ - 1] : 0.0; }

  /// Evaluates the loop at (t, y); returns false (with reason()) if the sensor loop of a
  /// forced Case A is singular.
  bool evaluate(double t, const double* y, Signals& s) {
    const auto xs = x(y);
    const auto xm = x_M(y);
    const auto ie = integral(y);
    const auto K_P1 = gain(y, 0), K_D1 = gain(y, 1), K_P2 = gain(y, 2), K_D2 = gain(y, 3);

    s.y = plant_.C * xs + plant_.d_o;
    s.y_M = ref_.C_M * xm;
    s.x_M_dot = ref_.A_M * xm + ref_.B_M * ref_.input(t);
    s.y_M_dot = ref_.C_M * s.x_M_dot;
    s.e = s.y_M - s.y;
    // The rate sensor: ẏ = C ẋ = w + CB u with w = C (A x + d_i).
    const Eigen::VectorXd w = plant_.C * (plant_.A * xs + plant_.d_i);
    Eigen::VectorXd u0 = K_I0_ * ie + (K_P0_ + K_P1) * s.e + K_P2 * s.y_M + K_D2 * s.y_M_dot;
    if (case_ == ControlCase::A) {
      u0 += K_D1 * (s.y_M_dot - w);
      if (CB_.isZero(0.0)) {
        s.u = u0;
      } else {
        const Eigen::MatrixXd loop = Eigen::MatrixXd::Identity(m_, m_) + K_D1 * CB_;
        Eigen::FullPivLU<Eigen::MatrixXd> lu(loop);
        if (!lu.isInvertible()) {
          reason_ = "the rate-sensor loop I + K_D1 CB became singular (Case A forced on CB != 0)";
          return false;
        }
        s.u = lu.solve(u0);
      }
    } else {
      s.u = u0;
    }
    s.x_dot = plant_.A * xs + plant_.B * s.u + plant_.d_i;
    s.e_dot = s.y_M_dot - plant_.C * s.x_dot;
    s.s = case_ == ControlCase::A
              ? Eigen::VectorXd(gains_.H1.asDiagonal() * s.e + gains_.H2.asDiagonal() * s.e_dot)
              : Eigen::VectorXd(gains_.H1.asDiagonal() * s.e);
    return true;
  }

  int rhs(double t, const double* y, double* y_dot) override {
    for (int i = 0; i < size_; ++i) {
      if (!std::isfinite(y[i])) return 1;  // recoverable: the solver retries a smaller step
    }
    if (!evaluate(t, y, sig_)) return -1;
    // A state beyond the divergence bounds ends the run here rather than at the next
    // sample: past them the gains typically escape in finite time and the solver would
    // otherwise grind through its step budget first.
    if (const std::string why = beyond_bounds(t, y, sig_.e); !why.empty()) {
      reason_ = why;
      return -1;
    }
    Eigen::Map<Eigen::VectorXd>(y_dot, n_) = sig_.x_dot;
    Eigen::Map<Eigen::VectorXd>(y_dot + n_, n_m_) = sig_.x_M_dot;
    Eigen::Map<Eigen::VectorXd>(y_dot + n_ + n_m_, m_) = sig_.e;
    const int off = n_ + n_m_ + m_;
    auto dK = [&](int k) { return Eigen::Map<Eigen::MatrixXd>(y_dot + off + k * m_ * m_, m_, m_); };
    // Case A: s = H1 e + H2 ė; Case B: s = H e, so both are K̇ = Γ s (regressor)ᵀ.
    dK(0) = gains_.Gamma_P1 * sig_.s * sig_.e.transpose();
    if (case_ == ControlCase::A) {
      dK(1) = gains_.Gamma_D1 * sig_.s * sig_.e_dot.transpose();
    } else {
      dK(1).setZero();
    }
    dK(2) = gains_.Gamma_P2 * sig_.s * sig_.y_M.transpose();
    dK(3) = gains_.Gamma_D2 * sig_.s * sig_.y_M_dot.transpose();
    if (has_quadrature_) {
      y_dot[size_ - 1] = options_.quadrature(t, Eigen::VectorXd(x(y)));
    }
    for (int i = 0; i < size_; ++i) {
      if (!std::isfinite(y_dot[i])) return 1;
    }
    return 0;
  }

  const std::string& reason() const { return reason_; }

  /// Empty, or why (t, y) is beyond the divergence bounds of the options.
  std::string beyond_bounds(double t, const double* y, const Eigen::VectorXd& e) const {
    const double e_max = e.cwiseAbs().maxCoeff();
    if (e_max > options_.max_abs_error) {
      return "diverged: |e_y| = " + number_text(e_max) + " exceeds " +
             number_text(options_.max_abs_error) + " at t = " + number_text(t) + " s";
    }
    const GainMatrices k = gains(y);
    const auto norms = k.norms();
    for (int i = 0; i < 4; ++i) {
      if (norms[i] > options_.max_gain_norm) {
        return std::string("diverged: ||") + kGainNames[i] + "|| = " + number_text(norms[i]) +
               " exceeds " + number_text(options_.max_gain_norm) + " at t = " + number_text(t) +
               " s";
      }
    }
    return {};
  }

 private:
  const LinearPlant& plant_;
  const ReferenceModel& ref_;
  const AdaptiveGains& gains_;
  ControlCase case_;
  const AdaptiveOptions& options_;
  int n_ = 0, n_m_ = 0, m_ = 0, size_ = 0;
  bool has_quadrature_ = false;
  Eigen::MatrixXd K_I0_, K_P0_, CB_;
  Signals sig_;
  std::string reason_;
};

}  // namespace

AdaptiveResult simulate_adaptive(const LinearPlant& plant_in, const ReferenceModel& ref_in,
                                 const AdaptiveGains& gains_in, const AdaptiveOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const LinearPlant plant = plant_in.completed();
  const ReferenceModel ref = ref_in.completed(plant.outputs());
  const int m = plant.outputs();
  const AdaptiveGains gains = gains_in.resolved(m);
  options.validate();

  AdaptiveResult result;
  result.case_forced = options.forced_case.has_value();
  result.control_case = result.case_forced ? *options.forced_case : case_from_plant(plant);
  if (result.case_forced) check_forced_case(plant, result.control_case);

  ClosedLoop loop(plant, ref, gains, result.control_case, options);
  std::vector<double> y0 = loop.initial_state();
  ode::Integrator integrator(loop, 0.0, y0, options.integrator);

  const double t_final = options.t_final_s;
  const double t_window = 0.9 * t_final;
  const auto samples = static_cast<long>(std::ceil(t_final / options.sample_interval_s - 1e-9));
  Eigen::VectorXd max_all = Eigen::VectorXd::Zero(m), max_last = Eigen::VectorXd::Zero(m);
  ClosedLoop::Signals sig;
  AdaptiveTrajectory& tr = result.trajectory;

  // Records the sample at (t, y); returns a reason when the run must stop there.
  auto record = [&](double t, const double* y) -> std::string {
    if (!loop.evaluate(t, y, sig)) return loop.reason();
    const GainMatrices k = loop.gains(y);
    tr.t_s.push_back(t);
    tr.x.emplace_back(loop.x(y));
    tr.x_M.emplace_back(loop.x_M(y));
    tr.y.push_back(sig.y);
    tr.y_M.push_back(sig.y_M);
    tr.y_M_dot.push_back(sig.y_M_dot);
    tr.e_y.push_back(sig.e);
    tr.e_y_dot.push_back(sig.e_dot);
    tr.integral_e_y.emplace_back(loop.integral(y));
    tr.u.push_back(sig.u);
    tr.gains.push_back(k);
    result.t_end_s = t;
    const Eigen::VectorXd abs_e = sig.e.cwiseAbs();
    if (!abs_e.allFinite()) return "the state became non-finite at t = " + number_text(t) + " s";
    max_all = max_all.cwiseMax(abs_e);
    if (t >= t_window - 1e-12) max_last = max_last.cwiseMax(abs_e);
    const auto norms = k.norms();
    for (int i = 0; i < 4; ++i)
      result.max_gain_norms[i] = std::max(result.max_gain_norms[i], norms[i]);
    if (std::string why = loop.beyond_bounds(t, y, sig.e); !why.empty()) return why;
    if (options.plant_limit) {
      std::string why = options.plant_limit(t, tr.x.back());
      if (!why.empty()) return why;
    }
    return {};
  };

  std::string stop = record(0.0, y0.data());
  for (long k = 1; stop.empty() && k <= samples; ++k) {
    const double t_out = std::min(t_final, static_cast<double>(k) * options.sample_interval_s);
    const ode::StepResult step = integrator.advance(t_out);
    if (step.outcome == ode::Outcome::failure) {
      // A divergence found inside the right-hand side is the reason; the solver's
      // complaint about the failed right-hand side is only its consequence.
      stop = !loop.reason().empty()
                 ? loop.reason()
                 : "solver failure at t = " + number_text(step.t) + " s: " + step.message;
      break;
    }
    stop = record(t_out, integrator.state());
  }

  const ode::Statistics stats = integrator.statistics();
  result.steps = stats.steps;
  result.rhs_evaluations = stats.rhs_evaluations;
  result.stable = stop.empty();
  result.reason = stop.empty() ? "completed" : stop;
  if (!tr.gains.empty()) {
    result.final_gains = tr.gains.back();
    result.final_gain_norms = result.final_gains.norms();
  }
  if (options.quadrature) {
    result.quadrature = result.stable ? loop.quadrature(integrator.state())
                                      : std::numeric_limits<double>::infinity();
  }
  result.max_abs_error_per_output = max_all;
  result.max_abs_error_last_10pct_per_output = max_last;
  if (result.stable) {
    result.max_abs_error = max_all.maxCoeff();
    result.max_abs_error_last_10pct = max_last.maxCoeff();
  } else {
    result.max_abs_error_per_output.setConstant(std::numeric_limits<double>::infinity());
    result.max_abs_error_last_10pct_per_output.setConstant(std::numeric_limits<double>::infinity());
  }
  result.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

std::string AdaptiveResult::BriefReport() const {
  std::ostringstream out;
  out.precision(4);
  out << "case " << case_name(control_case) << (case_forced ? " (forced)" : "") << ": "
      << (stable ? "stable" : "UNSTABLE") << " (" << reason << "), t_end " << t_end_s
      << " s, max|e_y| " << max_abs_error << ", last 10% " << max_abs_error_last_10pct
      << ", final gain norms";
  for (int i = 0; i < 4; ++i) out << " " << kGainNames[i] << " " << final_gain_norms[i];
  out << ", " << steps << " steps, " << rhs_evaluations << " rhs, " << wall_time_s << " s";
  return out.str();
}

}  // namespace flextune::adaptive
