// Time-domain metrics of a sampled step response, as DESIGN §9 defines them, for responses
// that come from anywhere: the arm simulator observes them as it runs (on its 1 ms grid);
// the adaptive PID and a user's own runs come as samples. One implementation, the
// accumulator, serves both.
#pragma once

#include <cmath>
#include <limits>
#include <vector>

namespace flextune::criterion {

struct StepMetrics {
  /// max(0, max_k (θ(t_k) − θref) / θref) · 100; for θref < 0 the same formula measures the
  /// overshoot beyond θref in the direction of the move (the mirror image of θref > 0).
  double overshoot_percent = 0;
  /// t_k of the last sample with |θ(t_k) − θref| > band·|θref| (0 if none); +∞ when that
  /// sample is the last one: the response is not settled.
  double settling_time_s = 0;
  /// First time θ reaches 0.9 θref minus first time it reaches 0.1 θref, each by linear
  /// interpolation between samples; +∞ if either is never reached.
  double rise_time_s = std::numeric_limits<double>::infinity();
  double peak_abs_command_V = 0;  ///< max_k |u(t_k)|
  double final_error_rad = 0;     ///< |θref − θ| at the last sample
  /// max_k |δ(t_k)|; NaN when the deflection was not given.
  double peak_tip_deflection_m = std::numeric_limits<double>::quiet_NaN();
  double peak_theta_rad = 0;  ///< θ(t_k) furthest in the direction of the move
  /// With a settling bound T: max over the samples at t_k > T and the last sample of
  /// |θ(t_k) − θref| / (band·|θref|), minus 1; NaN without a bound. It is ≤ 0 exactly when
  /// settling_time_s ≤ T (for every T: the last sample makes a response that has not
  /// settled read outside, also when T is past it), and unlike the settling time, which
  /// jumps by half a period when a peak of the decaying oscillation crosses the band edge,
  /// it is continuous in whatever shapes the response (a maximum of continuous functions
  /// over a fixed set of samples): what a tuner can model and take steps on
  /// (docs/tuning.md, "The settling requirement as a continuous excess").
  double settling_bound_excess = std::numeric_limits<double>::quiet_NaN();

  bool settled() const { return std::isfinite(settling_time_s); }
};

/// Feeds samples one at a time, in increasing time (the simulator's way).
class StepMetricsAccumulator {
 public:
  /// Throws std::invalid_argument when θref is zero or not finite (the band and the
  /// overshoot are fractions of θref) or the band fraction is outside (0, 1).
  /// settling_bound_s: the T of StepMetrics::settling_bound_excess (NaN: none; else finite
  /// and ≥ 0, or std::invalid_argument).
  explicit StepMetricsAccumulator(
      double theta_ref_rad, double band_fraction = 0.02,
      double settling_bound_s = std::numeric_limits<double>::quiet_NaN());
  /// One sample; t must increase strictly (throws std::invalid_argument otherwise).
  void add(double t_s, double theta_rad, double u_V, double delta_m);
  /// Same, without a tip deflection (peak_tip_deflection_m stays NaN).
  void add(double t_s, double theta_rad, double u_V);
  long samples() const { return count_; }
  /// The metrics of the samples so far (≥ 1; throws std::logic_error on none).
  StepMetrics finish() const;

 private:
  void add_sample(double t_s, double theta_rad, double u_V);
  double theta_ref_, band_, settling_bound_s_;
  double peak_band_ratio_after_bound_ = 0;  ///< max |e|/band over the samples after the bound
  long count_ = 0;
  long last_outside_k_ = -1;
  double last_outside_t_ = 0;
  double t_prev_ = 0, x_prev_ = 0;  ///< previous sample's time and θ/θref
  double t10_ = std::numeric_limits<double>::quiet_NaN();
  double t90_ = std::numeric_limits<double>::quiet_NaN();
  double peak_x_ = -std::numeric_limits<double>::infinity();
  double peak_abs_u_ = 0, peak_abs_delta_ = std::numeric_limits<double>::quiet_NaN();
  double last_error_ = 0;
};

/// Samples t, θ and u of equal length (≥ 1), t increasing; band as a fraction of |θref|
/// (DESIGN default 2 %). Throws std::invalid_argument on mismatched or empty inputs and on
/// θref = 0.
StepMetrics step_metrics(const std::vector<double>& t_s, const std::vector<double>& theta_rad,
                         const std::vector<double>& u_V, double theta_ref_rad,
                         double band_fraction = 0.02);
/// The same with the tip deflection δ (equally long), for peak_tip_deflection_m.
StepMetrics step_metrics(const std::vector<double>& t_s, const std::vector<double>& theta_rad,
                         const std::vector<double>& u_V, const std::vector<double>& delta_m,
                         double theta_ref_rad, double band_fraction = 0.02);

}  // namespace flextune::criterion
