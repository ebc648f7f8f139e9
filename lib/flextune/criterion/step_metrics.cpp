#include <flextune/criterion/step_metrics.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace flextune::criterion {

StepMetrics step_metrics(const std::vector<double>& t, const std::vector<double>& theta,
                         const std::vector<double>& u, double theta_ref, double band_fraction) {
  if (t.empty() || t.size() != theta.size() || t.size() != u.size()) {
    throw std::invalid_argument("step_metrics: t, theta and u must be non-empty and equally long");
  }
  if (!(band_fraction > 0 && band_fraction < 1)) {
    throw std::invalid_argument("step_metrics: band fraction must be in (0, 1)");
  }
  const double ref = std::fabs(theta_ref);
  const double band = band_fraction * std::max(ref, 1e-12);
  const double direction = theta_ref >= 0 ? 1.0 : -1.0;
  StepMetrics m;
  double peak = -INFINITY;
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (std::fabs(theta_ref - theta[i]) > band) m.settling_time_s = t[i];
    peak = std::max(peak, direction * theta[i]);
    m.peak_abs_command_V = std::max(m.peak_abs_command_V, std::fabs(u[i]));
  }
  m.overshoot_percent = ref > 0 ? std::max(0.0, 100.0 * (peak - ref) / ref) : 0.0;
  m.final_error_rad = theta_ref - theta.back();
  return m;
}

}  // namespace flextune::criterion
