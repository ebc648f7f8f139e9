#include <flextune/criterion/step_metrics.hpp>
#include <flextune/util/number_text.hpp>

#include <algorithm>
#include <stdexcept>
#include <string>

namespace flextune::criterion {

using util::number_text;

StepMetricsAccumulator::StepMetricsAccumulator(double theta_ref_rad, double band_fraction,
                                               double settling_bound_s)
    : theta_ref_(theta_ref_rad),
      band_(band_fraction * std::fabs(theta_ref_rad)),
      settling_bound_s_(settling_bound_s) {
  if (!std::isfinite(theta_ref_rad) || theta_ref_rad == 0) {
    throw std::invalid_argument("step metrics: theta_ref_rad = " + number_text(theta_ref_rad) +
                                ": must be non-zero and finite (the settling band and the "
                                "overshoot are fractions of theta_ref)");
  }
  if (!(band_fraction > 0 && band_fraction < 1)) {
    throw std::invalid_argument("step metrics: band_fraction = " + number_text(band_fraction) +
                                ": must be in (0, 1)");
  }
  if (!std::isnan(settling_bound_s) &&
      !(std::isfinite(settling_bound_s) && settling_bound_s >= 0)) {
    throw std::invalid_argument("step metrics: settling_bound_s = " +
                                number_text(settling_bound_s) + ": must be finite and >= 0");
  }
}

void StepMetricsAccumulator::add(double t_s, double theta_rad, double u_V, double delta_m) {
  add_sample(t_s, theta_rad, u_V);
  const double d = std::fabs(delta_m);
  peak_abs_delta_ = std::isnan(peak_abs_delta_) ? d : std::max(peak_abs_delta_, d);
}

void StepMetricsAccumulator::add(double t_s, double theta_rad, double u_V) {
  add_sample(t_s, theta_rad, u_V);
}

void StepMetricsAccumulator::add_sample(double t, double theta, double u) {
  if (count_ > 0 && !(t > t_prev_)) {
    throw std::invalid_argument("step metrics: sample times must be increasing (t = " +
                                number_text(t) + " after " + number_text(t_prev_) + ")");
  }
  const double error = theta_ref_ - theta;
  if (std::fabs(error) > band_) {
    last_outside_k_ = count_;
    last_outside_t_ = t;
  }
  if (t > settling_bound_s_) {  // false for NaN: no bound
    peak_band_ratio_after_bound_ = std::max(peak_band_ratio_after_bound_, std::fabs(error) / band_);
  }
  // x = θ/θref: the move's fraction, 1 at the target whatever the sign of θref.
  const double x = theta / theta_ref_;
  const auto crossing = [&](double level, double& when) {
    if (!std::isnan(when) || x < level) return;
    when = count_ == 0 || x == x_prev_
               ? t
               : t_prev_ + (level - x_prev_) / (x - x_prev_) * (t - t_prev_);
  };
  crossing(0.1, t10_);
  crossing(0.9, t90_);
  peak_x_ = std::max(peak_x_, x);
  peak_abs_u_ = std::max(peak_abs_u_, std::fabs(u));
  last_error_ = error;
  t_prev_ = t;
  x_prev_ = x;
  ++count_;
}

StepMetrics StepMetricsAccumulator::finish() const {
  if (count_ == 0) throw std::logic_error("step metrics: no samples");
  StepMetrics m;
  m.overshoot_percent = std::max(0.0, 100.0 * (peak_x_ - 1.0));
  m.settling_time_s = last_outside_k_ < 0             ? 0.0
                      : last_outside_k_ == count_ - 1 ? std::numeric_limits<double>::infinity()
                                                      : last_outside_t_;
  m.rise_time_s =
      std::isnan(t10_) || std::isnan(t90_) ? std::numeric_limits<double>::infinity() : t90_ - t10_;
  m.peak_abs_command_V = peak_abs_u_;
  m.final_error_rad = std::fabs(last_error_);
  m.peak_tip_deflection_m = peak_abs_delta_;
  m.peak_theta_rad = peak_x_ * theta_ref_;
  // The last sample counts whatever the bound: a bound at or past it then still reads a
  // response that has not settled as outside (Ts = +inf > T), and one that has as inside.
  if (!std::isnan(settling_bound_s_)) {
    m.settling_bound_excess =
        std::max(peak_band_ratio_after_bound_, std::fabs(last_error_) / band_) - 1.0;
  }
  return m;
}

namespace {

void require_lengths(std::size_t n, std::size_t theta, std::size_t u, std::size_t delta) {
  if (n == 0 || theta != n || u != n || delta != n) {
    throw std::invalid_argument("step_metrics: t (" + std::to_string(n) + "), theta (" +
                                std::to_string(theta) + "), u (" + std::to_string(u) +
                                ") and delta must be non-empty and equally long");
  }
}

}  // namespace

StepMetrics step_metrics(const std::vector<double>& t, const std::vector<double>& theta,
                         const std::vector<double>& u, double theta_ref, double band_fraction) {
  require_lengths(t.size(), theta.size(), u.size(), t.size());
  StepMetricsAccumulator acc(theta_ref, band_fraction);
  for (std::size_t i = 0; i < t.size(); ++i) acc.add(t[i], theta[i], u[i]);
  return acc.finish();
}

StepMetrics step_metrics(const std::vector<double>& t, const std::vector<double>& theta,
                         const std::vector<double>& u, const std::vector<double>& delta,
                         double theta_ref, double band_fraction) {
  require_lengths(t.size(), theta.size(), u.size(), delta.size());
  StepMetricsAccumulator acc(theta_ref, band_fraction);
  for (std::size_t i = 0; i < t.size(); ++i) acc.add(t[i], theta[i], u[i], delta[i]);
  return acc.finish();
}

}  // namespace flextune::criterion
