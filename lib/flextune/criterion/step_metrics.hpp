// Time-domain metrics of a sampled step response (DESIGN §3's "other criteria"), for
// responses that come from anywhere: the arm simulator observes them as it runs; the
// adaptive PID and a user's own runs come as samples.
#pragma once

#include <vector>

namespace flextune::criterion {

struct StepMetrics {
  double settling_time_s = 0;    ///< last time |θ − θref| was outside the band
  double overshoot_percent = 0;  ///< peak beyond θref, % of |θref| (0 if none)
  double peak_abs_command_V = 0;
  double final_error_rad = 0;  ///< θref − θ at the last sample
};

/// Samples t, θ and u of equal length (≥ 1); band as a fraction of |θref| (DESIGN default
/// 2 %). Throws std::invalid_argument on mismatched or empty inputs.
StepMetrics step_metrics(const std::vector<double>& t_s, const std::vector<double>& theta_rad,
                         const std::vector<double>& u_V, double theta_ref_rad,
                         double band_fraction = 0.02);

}  // namespace flextune::criterion
