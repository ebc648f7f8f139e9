#include <flextune/sim/metric.hpp>
#include <flextune/util/units.hpp>

#include <array>
#include <stdexcept>

namespace flextune::sim {
namespace {

struct MetricInfo {
  Metric metric;
  std::string_view name, unit;
  bool time_domain, secondary;
};

constexpr std::array<MetricInfo, 11> kMetrics = {{
    {Metric::criterion, "criterion", "m^2 s", false, false},
    {Metric::integral_delta_sq, "integral_delta_sq", "m^2 s", false, true},
    {Metric::integral_t_delta_sq, "integral_t_delta_sq", "m^2 s^2", false, true},
    {Metric::ise_error, "ise_error", "rad^2 s", false, true},
    {Metric::itae_error, "itae_error", "rad s^2", false, true},
    {Metric::settling_time_s, "settling_time_s", "s", true, false},
    {Metric::overshoot_percent, "overshoot_percent", "%", true, false},
    {Metric::rise_time_s, "rise_time_s", "s", true, false},
    {Metric::peak_abs_command_V, "peak_abs_command_V", "V", true, false},
    // |e(ts)| comes from the final state, with or without the grid.
    {Metric::final_error_deg, "final_error_deg", "deg", false, false},
    {Metric::peak_tip_deflection_m, "peak_tip_deflection_m", "m", true, false},
}};

const MetricInfo& info(Metric m) {
  return kMetrics[static_cast<std::size_t>(m)];
}

}  // namespace

const std::vector<Metric>& all_metrics() {
  static const std::vector<Metric> all = [] {
    std::vector<Metric> v;
    for (const auto& i : kMetrics) v.push_back(i.metric);
    return v;
  }();
  return all;
}

std::string_view metric_name(Metric metric) {
  return info(metric).name;
}
std::string_view metric_unit(Metric metric) {
  return info(metric).unit;
}

std::optional<Metric> find_metric(std::string_view name) {
  for (const auto& i : kMetrics) {
    if (i.name == name) return i.metric;
  }
  return std::nullopt;
}

std::string metric_name_list() {
  std::string s;
  for (const auto& i : kMetrics) {
    if (!s.empty()) s += ", ";
    s += i.name;
  }
  return s;
}

Metric parse_metric(std::string_view name) {
  if (auto m = find_metric(name)) return *m;
  throw std::invalid_argument("unknown metric '" + std::string(name) + "' (expected one of " +
                              metric_name_list() + ")");
}

bool needs_time_domain_metrics(Metric metric) {
  return info(metric).time_domain;
}
bool needs_secondary_criteria(Metric metric) {
  return info(metric).secondary;
}

void enable_metrics(SimulationOptions& options, const std::vector<Metric>& metrics) {
  for (Metric m : metrics) {
    if (needs_time_domain_metrics(m)) options.time_domain_metrics = true;
    if (needs_secondary_criteria(m)) options.secondary_criteria = true;
  }
}

double metric_value(const Criteria& c, Metric metric) {
  switch (metric) {
    case Metric::criterion:
      return c.criterion;
    case Metric::integral_delta_sq:
      return c.integral_delta_sq;
    case Metric::integral_t_delta_sq:
      return c.integral_t_delta_sq;
    case Metric::ise_error:
      return c.ise_error;
    case Metric::itae_error:
      return c.itae_error;
    case Metric::settling_time_s:
      return c.settling_time_s;
    case Metric::overshoot_percent:
      return c.overshoot_percent;
    case Metric::rise_time_s:
      return c.rise_time_s;
    case Metric::peak_abs_command_V:
      return c.peak_abs_command_V;
    case Metric::final_error_deg:
      return util::rad_to_deg(c.final_error_rad);
    case Metric::peak_tip_deflection_m:
      return c.peak_tip_deflection_m;
  }
  throw std::logic_error("metric_value: unknown metric");
}

}  // namespace flextune::sim
