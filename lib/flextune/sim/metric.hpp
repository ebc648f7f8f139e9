// The metrics of a step response by name (DESIGN §8–§9), one closed list shared by the
// simulator's JSON, data set columns, surrogate outputs, objectives and requirements.
// Names are those `flextune simulate --json` prints; values are in the unit the name
// states (final error in degrees at every interface, radians inside Criteria).
#pragma once

#include <flextune/sim/simulator.hpp>

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace flextune::sim {

enum class Metric {
  criterion,              ///< ∫δ²eᵗ dt, m² s (DESIGN §3)
  integral_delta_sq,      ///< ∫δ² dt, m² s
  integral_t_delta_sq,    ///< ∫tδ² dt, m² s²
  ise_error,              ///< ∫e² dt, rad² s
  itae_error,             ///< ∫t|e| dt, rad s²
  settling_time_s,        ///< +∞ when not settled
  overshoot_percent,      ///< %
  rise_time_s,            ///< 10 % → 90 % of θref; +∞ if never
  peak_abs_command_V,     ///< max |u| after saturation
  final_error_deg,        ///< |e(ts)|
  peak_tip_deflection_m,  ///< max |δ|
};

/// Every metric, in the order above.
const std::vector<Metric>& all_metrics();
std::string_view metric_name(Metric metric);
/// Unit text for reports ("s", "%", "V", "deg", "m", "m^2 s", ...).
std::string_view metric_unit(Metric metric);
/// The metric of a name, or nothing.
std::optional<Metric> find_metric(std::string_view name);
/// The metric of a name; throws std::invalid_argument naming it and listing the names.
Metric parse_metric(std::string_view name);
/// "criterion, integral_delta_sq, ..." for messages.
std::string metric_name_list();

/// Whether the simulator must observe the response on the DESIGN §9 grid
/// (SimulationOptions::time_domain_metrics) for this metric.
bool needs_time_domain_metrics(Metric metric);
/// Whether it needs the extra quadratures (SimulationOptions::secondary_criteria).
bool needs_secondary_criteria(Metric metric);
/// Turns on what `metrics` need in `options` (leaves the rest as it is).
void enable_metrics(SimulationOptions& options, const std::vector<Metric>& metrics);

/// The metric's value in one run's criteria (final error converted to degrees). NaN when
/// the run did not compute it.
double metric_value(const Criteria& criteria, Metric metric);

}  // namespace flextune::sim
