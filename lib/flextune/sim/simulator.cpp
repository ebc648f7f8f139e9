#include <flextune/criterion/step_metrics.hpp>
#include <flextune/sim/arm_dynamics.hpp>
#include <flextune/sim/fast_oracle.hpp>
#include <flextune/sim/grid_metrics.hpp>
#include <flextune/sim/simulator.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <optional>
#include <sstream>
#include <stdexcept>

// Integrator choice, by measurement (2-core Debian 12 VM, N = 2, criterion only; 16 tasks
// across the default domain against a DP5 run at rtol 1e-13; docs/performance.md has the
// table; times are CPU per 10 s run of the default task at Kvc = 2e5, bench_simulation):
//  - Debian's SUNDIALS is built without optimisation, so vector kernels dominated the
//    cost; util/fast_nvector replaces them (8 ms -> 2.8 ms for the same run).
//  - CVODE Adams (fixed point) needs the fewest RHS evaluations (14 500 against Cash–Karp's
//    30 200 at these tolerances) but its per-step overhead (unoptimised library code)
//    makes it 5.7 ms; BDF is worse (8.7 ms).
//  - ARKODE ERK pairs have little per-step overhead. The |δ|δ̇ term has a kink at δ = 0
//    that caps the benefit of high order: Verner 6(5) and Fehlberg 8(7) were slower and
//    less accurate than the 5th-order pairs. Cash–Karp 5(4) at rtol 1e-8 and absolute
//    tolerance 1e-10 per radian of move gave a worst error of 5.8e-7 (Dormand–Prince at
//    the same settings: 1.3e-6, and 40 % slower). It is the default.
// All three integrators stay available (IntegratorSettings::method) for cross-checking.
// Since issue 13 the default is dop853 (sim/fast_oracle.hpp, 12× faster at N = 2 and
// within 1e-7 on random tasks) for the built-in laws pd and mpid; the paragraphs above
// describe the SUNDIALS path, which runs every other law (sundials_equivalent()) and
// whatever --integrator names.

namespace flextune::sim {

IntegratorSettings IntegratorSettings::defaults_for(ode::Method method) {
  IntegratorSettings s;
  s.method = method;
  if (method != ode::Method::dop853) {
    s.relative_tolerance = kSundialsRelativeTolerance;
    s.absolute_tolerance = kSundialsAbsoluteTolerance;
  }
  return s;
}

IntegratorSettings IntegratorSettings::sundials_equivalent() const {
  if (method != ode::Method::dop853) return *this;
  IntegratorSettings s = *this;
  s.method = ode::Method::arkode_erk;
  s.relative_tolerance =
      kSundialsRelativeTolerance * (relative_tolerance / kDop853RelativeTolerance);
  s.absolute_tolerance =
      kSundialsAbsoluteTolerance * (absolute_tolerance / kDop853AbsoluteTolerance);
  return s;
}

IntegratorSettings IntegratorSettings::tightened(double factor) const {
  IntegratorSettings s = *this;
  s.relative_tolerance /= factor;
  s.absolute_tolerance /= factor;
  return s;
}

namespace {

void require(bool ok, const std::string& name, double value, const char* rule) {
  if (!ok) {
    std::ostringstream out;
    out.precision(10);
    out << "invalid simulation option " << name << " = " << value << ": must be " << rule;
    throw std::invalid_argument(out.str());
  }
}

}  // namespace

void SimulationOptions::validate(const plant::ArmModel& model) const {
  require(std::isfinite(theta_ref_rad), "theta_ref_rad", theta_ref_rad, "finite");
  require(std::isfinite(t_final_s) && t_final_s > 0, "t_final_s", t_final_s, "finite and > 0");
  require(std::isfinite(metrics_interval_s) && metrics_interval_s > 0, "metrics_interval_s",
          metrics_interval_s, "finite and > 0");
  // A horizon shorter than one interval of the §9 grid resolves none of the metrics. It
  // also printed a negative criterion: the integrator's first step is longer than such a
  // horizon, and the value at t_final is interpolated back (cubic Hermite) from far beyond.
  if (!(t_final_s >= metrics_interval_s)) {
    std::ostringstream out;
    out.precision(10);
    out << "invalid simulation option t_final_s = " << t_final_s
        << ": must be >= metrics_interval_s = " << metrics_interval_s
        << " s (the grid of the time-domain metrics)";
    throw std::invalid_argument(out.str());
  }
  if (time_domain_metrics) {
    require(theta_ref_rad != 0, "theta_ref_rad", theta_ref_rad,
            "non-zero for the time-domain metrics (the settling band and the overshoot are "
            "fractions of theta_ref)");
  }
  // The criterion's weight e^t overflows a double beyond t = 709.78 s; a longer horizon
  // would fail in the solver and read as an unstable run.
  require(t_final_s <= 700, "t_final_s", t_final_s, "<= 700 s (the weight e^t overflows)");
  require(wall_time_limit_s > 0, "wall_time_limit_s", wall_time_limit_s,
          "> 0 (infinity: no limit)");
  require(max_abs_error_rad > 0, "max_abs_error_rad", max_abs_error_rad, "> 0");
  require(max_abs_deflection_fraction_of_length > 0, "max_abs_deflection_fraction_of_length",
          max_abs_deflection_fraction_of_length, "> 0");
  require(max_abs_command_V > 0, "max_abs_command_V (u_max)", max_abs_command_V, "> 0");
  require(std::isfinite(sample_interval_s) && sample_interval_s >= 0, "sample_interval_s",
          sample_interval_s, "finite and >= 0");
  require(settling_band_fraction > 0 && settling_band_fraction < 1, "settling_band_fraction",
          settling_band_fraction, "in (0, 1)");
  require(
      std::isnan(settling_bound_s) || (std::isfinite(settling_bound_s) && settling_bound_s >= 0),
      "settling_bound_s", settling_bound_s, "finite and >= 0 (NaN: none)");
  require(integrator.relative_tolerance > 0 && integrator.relative_tolerance < 1,
          "relative_tolerance", integrator.relative_tolerance, "in (0, 1)");
  require(integrator.absolute_tolerance > 0, "absolute_tolerance", integrator.absolute_tolerance,
          "> 0");
  const auto check_initial = [&](const std::vector<double>& v, const char* name) {
    if (!v.empty() && static_cast<int>(v.size()) != model.dof()) {
      throw std::invalid_argument(std::string("invalid simulation option ") + name + ": has " +
                                  std::to_string(v.size()) + " entries, the arm has " +
                                  std::to_string(model.dof()) + " coordinates");
    }
    for (double x : v) require(std::isfinite(x), name, x, "finite");
  };
  check_initial(initial_positions, "initial_positions");
  check_initial(initial_rates, "initial_rates");
}

namespace {

// Feeds the observed response to the §9 metrics and stores the trajectory.
class Observer {
 public:
  Observer(const plant::ArmModel& model, const ArmDynamics& dynamics,
           const SimulationOptions& options, SimulationResult& result)
      : model_(model), dynamics_(dynamics), options_(options), result_(result) {
    if (options.time_domain_metrics) {
      metrics_.emplace(options.theta_ref_rad, options.settling_band_fraction,
                       options.settling_bound_s);
    }
  }

  void observe(double t, const double* y, bool metrics, bool store) {
    const control::Signals s = signals_of(model_, options_.theta_ref_rad, t, y);
    const double u = dynamics_.command(t, y);
    if (metrics) metrics_->add(t, s.theta_rad, u, s.delta_m);
    if (store) {
      Trajectory& tr = result_.trajectory;
      tr.t_s.push_back(t);
      tr.theta_rad.push_back(s.theta_rad);
      tr.theta_dot_rad_s.push_back(s.theta_dot_rad_s);
      tr.delta_m.push_back(s.delta_m);
      tr.delta_dot_m_s.push_back(s.delta_dot_m_s);
      tr.u_V.push_back(u);
      tr.y_tip_m.push_back(model_.params.link_length_m * s.theta_rad + s.delta_m);
      const int n = model_.dof();
      tr.positions.emplace_back(y, y + n);
      tr.rates.emplace_back(y + n, y + 2 * n);
    }
  }

  /// What observe() would feed the metrics at (t, y).
  detail::GridSample sample(double t, const double* y) const {
    const control::Signals s = signals_of(model_, options_.theta_ref_rad, t, y);
    return {s.theta_rad, dynamics_.command(t, y), s.delta_m};
  }

  /// The metrics of a logged run (sim/grid_metrics.hpp), instead of the observed points'.
  void set_logged(const criterion::StepMetrics& m) { logged_ = m; }

  void finish(Criteria& c) const {
    if (!metrics_) return;
    const criterion::StepMetrics m = logged_ ? *logged_ : metrics_->finish();
    c.settling_time_s = m.settling_time_s;
    c.overshoot_percent = m.overshoot_percent;
    c.rise_time_s = m.rise_time_s;
    c.peak_theta_rad = m.peak_theta_rad;
    c.peak_abs_command_V = m.peak_abs_command_V;
    c.final_error_rad = m.final_error_rad;
    c.peak_tip_deflection_m = m.peak_tip_deflection_m;
    c.settling_bound_excess = m.settling_bound_excess;
  }

 private:
  const plant::ArmModel& model_;
  const ArmDynamics& dynamics_;
  const SimulationOptions& options_;
  SimulationResult& result_;
  std::optional<criterion::StepMetricsAccumulator> metrics_;
  std::optional<criterion::StepMetrics> logged_;
};

bool all_finite(const double* y, int n) {
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(y[i])) return false;
  }
  return true;
}

std::string describe_divergence(const char* what, double t) {
  std::ostringstream out;
  out.precision(4);
  out << (std::string(what).find("chatter") != std::string::npos ? "stopped: " : "diverged: ")
      << what << " at t = " << t << " s";
  return out.str();
}

// The SUNDIALS path: integrates with `settings` from y0, stopping at every observation
// target (next_target) and at the roots; leaves the end time, state and integrals.
template <class NextTarget, class Observe>
void run_sundials(ArmDynamics& dynamics, const IntegratorSettings& settings,
                  const SimulationOptions& options, const std::vector<double>& y0,
                  NextTarget&& next_target, Observe&& observe, SimulationResult& result, double& t,
                  std::vector<double>& y_end, std::vector<double>& integrals) {
  const int n = dynamics.dof();
  ode::Options ode_options;
  ode_options.method = settings.method;
  ode_options.erk_table = settings.erk_table;
  ode_options.relative_tolerance = settings.relative_tolerance;
  // For a linear arm the whole response scales with θref (the criterion with θref²), so
  // the absolute tolerances scale with it too: the relative accuracy of the criterion is
  // then the same for a 5° move as for a 25° one.
  const double move = std::max(std::fabs(options.theta_ref_rad), 1e-2);
  const double state_atol = settings.absolute_tolerance * move;
  ode_options.absolute_tolerance.assign(dynamics.size(), state_atol);
  for (int i = 2 * n; i < dynamics.size(); ++i) {
    ode_options.absolute_tolerance[i] = state_atol * move * 1e-3;
  }
  ode_options.max_steps = settings.max_steps;
  ode_options.stop_time_s = options.t_final_s;
  Deadline deadline(options.wall_time_limit_s);
  dynamics.set_deadline(&deadline);
  ode::Integrator integrator(dynamics, 0.0, y0, ode_options);

  const double t_final = options.t_final_s;
  const double time_eps = 1e-9 * t_final;
  double last_switch_t = -1.0, window_start_t = 0.0;
  int switches_in_window = 0;
  constexpr double kChatterWindow_s = 1e-3;
  constexpr int kMaxSwitchesPerWindow = 200;
  while (t < t_final - time_eps) {
    const ode::StepResult step = integrator.advance(next_target());
    t = step.t;
    if (step.outcome == ode::Outcome::failure) {
      result.stable = false;
      result.reason = "solver failure (" + step.message + ")";
      if (deadline.has_passed()) {
        result.failed = true;
        result.reason = deadline.reason(t, t_final);
      }
      break;
    }
    if (!all_finite(integrator.state(), dynamics.size())) {
      result.stable = false;
      result.reason = describe_divergence("the state became non-finite", t);
      break;
    }
    if (step.outcome == ode::Outcome::root) {
      if (step.roots_found[0] != 0) {
        result.stable = false;
        result.reason = describe_divergence("|theta - theta_ref| exceeded its bound", t);
        break;
      }
      if (step.roots_found[1] != 0) {
        result.stable = false;
        result.reason = describe_divergence("|tip deflection| exceeded its bound", t);
        break;
      }
      // A switching function of the law crossed zero. A zero exactly at the restart
      // point (ė = 0 at t = 0, for instance) is reported again; restart only once there.
      if (t > last_switch_t) {
        integrator.restart_after_discontinuity();
        last_switch_t = t;
      }
      // An exact sign can make the switching surface attractive (a sliding mode): the
      // crossings then come ever closer (Zeno) and the run would never end. Detect it.
      if (t - window_start_t > kChatterWindow_s) {
        window_start_t = t;
        switches_in_window = 0;
      }
      if (++switches_in_window > kMaxSwitchesPerWindow) {
        result.stable = false;
        result.reason = describe_divergence(
            "the law's switching function chatters (sliding mode; use a smoothed sign)", t);
        break;
      }
      continue;
    }
    observe(t, integrator.state());
  }

  const double* y = integrator.state();
  y_end.assign(y, y + 2 * n);
  integrals.assign(y + 2 * n, y + dynamics.size());
  const ode::Statistics stats = integrator.statistics();
  result.rhs_evaluations = stats.rhs_evaluations;
  result.steps = stats.steps;
  dynamics.set_deadline(nullptr);
}

}  // namespace

namespace {

// A run stopped by its wall-clock limit: no verdict, no criteria (they would be those of a
// partial run, and a partial ∫δ²eᵗ looks like a good gain).
SimulationResult failed_result(SimulationResult result, std::string reason, double t_end_s) {
  result.stable = false;
  result.settled = false;
  result.failed = true;
  result.reason = std::move(reason);
  result.t_end_s = t_end_s;
  Criteria nan;
  nan.criterion = std::numeric_limits<double>::quiet_NaN();
  result.criteria = nan;
  return result;
}

}  // namespace

SimulationResult fast::criterion_result(Outcome out, const SimulationOptions& options) {
  SimulationResult result;
  result.stable = out.stable;
  result.reason = "completed";
  if (!out.stable) {
    result.reason = out.solver_failure ? "solver failure (" + out.stop_reason + ")"
                                       : describe_divergence(out.stop_reason.c_str(), out.t_end_s);
  }
  result.rhs_evaluations = out.rhs_evaluations;
  result.steps = out.steps;
  if (out.time_limit) return failed_result(std::move(result), out.stop_reason, out.t_end_s);
  Criteria& c = result.criteria;
  c.criterion =
      result.stable ? out.integrals[kWeightedDeltaSq] : std::numeric_limits<double>::infinity();
  if (out.integrals.size() == static_cast<std::size_t>(kIntegralCount)) {
    c.integral_delta_sq = out.integrals[kDeltaSq];
    c.integral_t_delta_sq = out.integrals[kTimeDeltaSq];
    c.ise_error = out.integrals[kErrorSq];
    c.itae_error = out.integrals[kTimeAbsError];
  }
  result.t_end_s = out.t_end_s;
  const double final_error = std::fabs(options.theta_ref_rad - out.state[0]);
  c.final_error_rad = final_error;
  result.settled = result.stable && options.theta_ref_rad != 0 &&
                   final_error <= options.settling_band_fraction * std::fabs(options.theta_ref_rad);
  return result;
}

SimulationResult simulate(const plant::ArmModel& model, const control::ControlLaw& law,
                          const SimulationOptions& options) {
  options.validate(model);
  const auto start = std::chrono::steady_clock::now();
  const int n = model.dof();

  const ArmDynamics::Limits limits{
      options.max_abs_error_rad,
      options.max_abs_deflection_fraction_of_length * model.params.link_length_m,
      options.max_abs_command_V};
  ArmDynamics dynamics(model, law, options.theta_ref_rad, limits, options.secondary_criteria);

  std::vector<double> y0(dynamics.size(), 0.0);
  for (int i = 0; i < n; ++i) {
    if (!options.initial_positions.empty()) y0[i] = options.initial_positions[i];
    if (!options.initial_rates.empty()) y0[n + i] = options.initial_rates[i];
  }

  SimulationResult result;
  Observer observer(model, dynamics, options, result);
  const double t_final = options.t_final_s;
  const bool store = options.sample_interval_s > 0;
  const bool metrics = options.time_domain_metrics;
  // Metrics are observed at k·metrics_interval_s (§9's grid, t_final included), samples
  // stored at i·sample_interval_s; both computed, not accumulated, so there is no drift.
  // The integrator is stopped (SUNDIALS) or interpolated (dop853) at whichever comes next.
  const double time_eps = 1e-9 * t_final;
  long next_metric = 0, next_sample = 0;
  auto metric_time = [&](long i) { return std::min(t_final, i * options.metrics_interval_s); };
  auto sample_time = [&](long i) { return std::min(t_final, i * options.sample_interval_s); };
  auto next_target = [&] {
    double target = t_final;
    if (metrics) target = std::min(target, metric_time(next_metric));
    if (store) target = std::min(target, sample_time(next_sample));
    return target;
  };
  auto observe = [&](double t, const double* y) {
    const bool at_metric = metrics && t >= metric_time(next_metric) - time_eps;
    if (at_metric) ++next_metric;
    const bool take = store && t >= sample_time(next_sample) - time_eps;
    if (take) ++next_sample;
    if (at_metric || take) observer.observe(t, y, at_metric, take);
  };
  observe(0.0, y0.data());

  result.stable = true;
  result.reason = "completed";
  double t = 0.0;
  std::vector<double> y_end;
  std::vector<double> integrals;
  const std::optional<control::Gains> fast_gains =
      options.integrator.method == ode::Method::dop853 ? fast::supported_gains(law) : std::nullopt;
  if (fast_gains && !metrics && !store) {
    // Criterion only: reported as the batch oracle reports its lanes.
    SimulationResult r =
        fast::criterion_result(fast::run(model, *fast_gains, options, y0, nullptr), options);
    r.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return r;
  }
  if (fast_gains) {
    bool final_observed = false;
    fast::Observation observation;
    if (metrics && !store) {
      // Metrics alone: the run logs its steps and the metrics are found from the few grid
      // points that decide them (sim/grid_metrics.hpp), bit for bit those of every point.
      observation.logged_steps = [&](const std::vector<fast::LoggedStep>& steps,
                                     const fast::StepStates& states) {
        const detail::GridSpec grid{options.theta_ref_rad, options.settling_band_fraction,
                                    options.metrics_interval_s, t_final, options.settling_bound_s};
        observer.set_logged(detail::grid_metrics(
            grid, y0.data(), steps, states,
            [&](double t_s, const double* y) { return observer.sample(t_s, y); }));
      };
    } else {
      observation.next_time = [&] {
        return final_observed || !(metrics || store) ? std::numeric_limits<double>::infinity()
                                                     : next_target();
      };
      observation.observe = [&](double t_obs, const double* y) {
        observe(t_obs, y);
        if (t_obs >= t_final - time_eps) final_observed = true;
      };
    }
    fast::Outcome out =
        fast::run(model, *fast_gains, options, y0, metrics || store ? &observation : nullptr);
    t = out.t_end_s;
    if (out.time_limit) {
      result.rhs_evaluations = out.rhs_evaluations;
      result.steps = out.steps;
      result = failed_result(std::move(result), out.stop_reason, t);
      result.wall_time_s =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      return result;
    }
    if (!out.stable) {
      result.stable = false;
      result.reason = out.solver_failure ? "solver failure (" + out.stop_reason + ")"
                                         : describe_divergence(out.stop_reason.c_str(), t);
    }
    y_end = std::move(out.state);
    integrals = std::move(out.integrals);
    result.rhs_evaluations = out.rhs_evaluations;
    result.steps = out.steps;
  } else {
    // SUNDIALS: the method asked for, or (dop853 asked for a law it does not take) the
    // equivalent ARKODE settings.
    const IntegratorSettings settings = options.integrator.method == ode::Method::dop853
                                            ? options.integrator.sundials_equivalent()
                                            : options.integrator;
    run_sundials(dynamics, settings, options, y0, next_target, observe, result, t, y_end,
                 integrals);
    if (result.failed) {
      std::string why = result.reason;
      result = failed_result(std::move(result), std::move(why), t);
      result.wall_time_s =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      return result;
    }
  }

  const double* y = y_end.data();
  Criteria& c = result.criteria;
  c.criterion =
      result.stable ? integrals[kWeightedDeltaSq] : std::numeric_limits<double>::infinity();
  if (integrals.size() == static_cast<std::size_t>(kIntegralCount)) {
    c.integral_delta_sq = integrals[kDeltaSq];
    c.integral_t_delta_sq = integrals[kTimeDeltaSq];
    c.ise_error = integrals[kErrorSq];
    c.itae_error = integrals[kTimeAbsError];
  }
  observer.finish(c);
  result.t_end_s = t;
  // §9: settled ⇔ the last grid sample (t_final, this state) is inside the band.
  const double final_error = std::fabs(options.theta_ref_rad - y[0]);
  c.final_error_rad = final_error;
  result.settled = result.stable && options.theta_ref_rad != 0 &&
                   final_error <= options.settling_band_fraction * std::fabs(options.theta_ref_rad);
  result.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace flextune::sim
