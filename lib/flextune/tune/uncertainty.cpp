#include <flextune/data/design.hpp>
#include <flextune/io/plant_file.hpp>
#include <flextune/tune/uncertainty.hpp>
#include <flextune/util/joined.hpp>
#include <flextune/util/named.hpp>
#include <flextune/util/number_text.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

namespace flextune::tune {

using util::number_text;

const std::vector<std::string>& uncertain_parameter_names() {
  static const std::vector<std::string> names = {"payload_kg", "L",  "EI", "rho", "Jh",
                                                 "bv",         "ku", "Jt", "zeta"};
  return names;
}

namespace {
constexpr util::Named<Sampling> kSamplings[] = {
    {Sampling::grid, "grid", ""}, {Sampling::lhs, "lhs", ""}, {Sampling::sobol, "sobol", ""}};
}  // namespace

std::string_view sampling_name(Sampling sampling) {
  return util::entry_of(kSamplings, sampling).name;
}

Sampling parse_sampling(std::string_view name) {
  if (const auto* s = util::entry_named(kSamplings, name)) return s->value;
  throw std::invalid_argument("sampling '" + std::string(name) + "' is not one of " +
                              util::joined(util::names_of(kSamplings)));
}

namespace {

// M: the samples asked for, or 10 per parameter.
std::size_t resolved_samples(const UncertaintySet& set) {
  return set.samples > 0 ? static_cast<std::size_t>(set.samples) : 10 * set.parameters.size();
}

// A grid's points per axis: the least n ≥ 2 with n^d ≥ m.
std::size_t grid_axis_points(std::size_t d, std::size_t m) {
  std::size_t n = 1;
  while (std::pow(static_cast<double>(n), static_cast<double>(d)) < static_cast<double>(m)) ++n;
  return std::max<std::size_t>(n, 2);
}

// n^d, or kMaxUncertaintySamples + 1 once it is beyond the cap (no overflow).
std::size_t grid_size(std::size_t d, std::size_t m) {
  const std::size_t n = grid_axis_points(d, m);
  const auto cap = static_cast<std::size_t>(kMaxUncertaintySamples);
  std::size_t total = 1;
  for (std::size_t k = 0; k < d; ++k) {
    total *= n;
    if (total > cap) return cap + 1;
  }
  return total;
}

}  // namespace

void UncertaintySet::validate() const {
  const auto& names = uncertain_parameter_names();
  for (std::size_t i = 0; i < parameters.size(); ++i) {
    const UncertainParameter& p = parameters[i];
    if (std::find(names.begin(), names.end(), p.name) == names.end()) {
      throw std::invalid_argument("uncertain parameter '" + p.name + "' is not one of " +
                                  util::joined(names));
    }
    for (std::size_t j = 0; j < i; ++j) {
      if (parameters[j].name == p.name) {
        throw std::invalid_argument("uncertain parameter '" + p.name + "' is given twice");
      }
    }
    if (!(std::isfinite(p.lower) && std::isfinite(p.upper) && p.lower < p.upper)) {
      throw std::invalid_argument("uncertain." + p.name + ": the range [" + number_text(p.lower) +
                                  ", " + number_text(p.upper) +
                                  "] must be finite with min below max");
    }
  }
  if (parameters.empty()) throw std::invalid_argument("uncertain: no parameter");
  if (samples < 0 || samples > kMaxUncertaintySamples) {
    throw std::invalid_argument("samples = " + std::to_string(samples) + ": must be in 0.." +
                                std::to_string(kMaxUncertaintySamples) + " (0: automatic)");
  }
  if (sampling == Sampling::sobol && parameters.size() > data::kSobolMaxDimensions) {
    throw std::invalid_argument("sobol sampling covers at most " +
                                std::to_string(data::kSobolMaxDimensions) + " parameters, not " +
                                std::to_string(parameters.size()));
  }
  if (corners && parameters.size() > 10) {
    throw std::invalid_argument("corners of " + std::to_string(parameters.size()) +
                                " parameters are too many (2^d, d ≤ 10)");
  }
  // A grid's size is known before it is built; the others' with their corners once built.
  const bool too_many =
      sampling == Sampling::grid
          ? grid_size(parameters.size(), resolved_samples(*this)) >
                static_cast<std::size_t>(kMaxUncertaintySamples)
          : sample_points(*this).size() > static_cast<std::size_t>(kMaxUncertaintySamples);
  if (too_many) {
    throw std::invalid_argument("the set has more than " + std::to_string(kMaxUncertaintySamples) +
                                " points (a grid of d parameters has ⌈M^(1/d)⌉^d; corners 2^d)");
  }
}

UncertaintySet with_automatic_samples(UncertaintySet set, const RobustObjectiveSpec& spec) {
  if (set.samples != 0) return set;
  const int d = static_cast<int>(set.parameters.size());
  set.samples = 10 * d;
  if (spec.measure == RobustMeasure::cvar && d == 1 && set.sampling == Sampling::grid) {
    set.samples = spec.cvar_grid_count(10, 20, set.samples);
  }
  return set;
}

std::vector<std::vector<double>> sample_points(const UncertaintySet& set) {
  const std::size_t d = set.parameters.size();
  if (d == 0) return {};
  const std::size_t m = resolved_samples(set);
  std::vector<std::vector<double>> unit;
  if (set.sampling == Sampling::grid) {
    // n per axis, n^d ≥ m; the first axis varies slowest.
    const std::size_t n = grid_axis_points(d, m);
    const std::size_t total = grid_size(d, m);
    if (total > static_cast<std::size_t>(kMaxUncertaintySamples)) {
      throw std::invalid_argument("a grid of " + std::to_string(total) + " points (at most " +
                                  std::to_string(kMaxUncertaintySamples) + ")");
    }
    for (std::size_t index = 0; index < total; ++index) {
      std::vector<double> u(d);
      std::size_t rest = index;
      for (std::size_t k = d; k-- > 0;) {
        u[k] = static_cast<double>(rest % n) / static_cast<double>(n - 1);
        rest /= n;
      }
      unit.push_back(std::move(u));
    }
  } else {
    unit = data::unit_design(
        set.sampling == Sampling::lhs ? data::DesignKind::lhs : data::DesignKind::sobol, m, d,
        set.seed);
  }
  std::vector<std::vector<double>> points;
  const auto scaled = [&](const std::vector<double>& u) {
    std::vector<double> p(d);
    for (std::size_t k = 0; k < d; ++k) {
      const UncertainParameter& q = set.parameters[k];
      // Ends exactly: u = 1 gives upper, not lower + (upper − lower) rounded.
      p[k] = u[k] >= 1 ? q.upper : std::min(q.upper, q.lower + u[k] * (q.upper - q.lower));
    }
    return p;
  };
  for (const auto& u : unit) points.push_back(scaled(u));
  if (set.corners) {
    for (std::size_t c = 0; c < (std::size_t{1} << d); ++c) {
      std::vector<double> u(d);
      for (std::size_t k = 0; k < d; ++k) u[k] = (c >> k) & 1U ? 1.0 : 0.0;
      std::vector<double> p = scaled(u);
      if (std::find(points.begin(), points.end(), p) == points.end()) points.push_back(p);
    }
  }
  return points;
}

PlantPoint plant_at(const plant::ArmParams& nominal, double nominal_payload_kg,
                    const std::vector<UncertainParameter>& parameters,
                    const std::vector<double>& point) {
  PlantPoint out{nominal, nominal_payload_kg};
  nlohmann::json symbols = nlohmann::json::object();
  for (std::size_t k = 0; k < parameters.size(); ++k) {
    if (parameters[k].name == "payload_kg") {
      out.payload_kg = point[k];
    } else {
      symbols[parameters[k].name] = point[k];
    }
  }
  io::apply_plant_json(symbols, "uncertain", out.arm);
  out.arm.payload_mass_kg = out.payload_kg;
  if (const std::string why = out.arm.validation_error(); !why.empty()) {
    throw std::invalid_argument("the plant there is invalid: " + why);
  }
  return out;
}

double RobustObjectiveSpec::aggregate(const std::vector<double>& values) const {
  if (values.empty()) throw std::invalid_argument("a robust objective of no samples");
  const double m = static_cast<double>(values.size());
  const double mean = std::accumulate(values.begin(), values.end(), 0.0) / m;
  switch (measure) {
    case RobustMeasure::worst_case:
      return *std::max_element(values.begin(), values.end());
    case RobustMeasure::mean:
      return mean;
    case RobustMeasure::mean_plus_k_std: {
      double ss = 0;
      for (double v : values) ss += (v - mean) * (v - mean);
      return mean + k * std::sqrt(ss / m);
    }
    case RobustMeasure::cvar: {
      const std::size_t worst = cvar_count(values.size());
      std::vector<double> sorted = values;
      std::partial_sort(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(worst),
                        sorted.end(), std::greater<>());
      return std::accumulate(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(worst),
                             0.0) /
             static_cast<double>(worst);
    }
  }
  return mean;
}

std::size_t RobustObjectiveSpec::cvar_count(std::size_t m) const {
  // ⌈(1 − α) m⌉, with (1 − α) m computed so that 0.2 · 10 is 2, not 3 after rounding.
  const double share = (1 - alpha) * static_cast<double>(m);
  const auto worst = static_cast<std::size_t>(std::ceil(share - 1e-9 * static_cast<double>(m)));
  return std::clamp<std::size_t>(worst, 1, m);
}

int RobustObjectiveSpec::cvar_grid_count(int from, int to, int fallback) const {
  for (int n = from; n <= to; ++n) {
    const double share = (1 - alpha) * (n - 1);
    if (std::fabs(share - std::round(share)) < 1e-9) return n;
  }
  return fallback;
}

void RobustObjectiveSpec::validate() const {
  if (measure == RobustMeasure::mean_plus_k_std && !(k > 0 && k <= 100)) {
    throw std::invalid_argument("robust '" + name() + "': k must be in (0, 100]");
  }
  if (measure == RobustMeasure::cvar && !(alpha > 0 && alpha < 1)) {
    throw std::invalid_argument("robust '" + name() + "': alpha must be in (0, 1)");
  }
}

std::string RobustObjectiveSpec::name() const {
  switch (measure) {
    case RobustMeasure::worst_case:
      return "worst-case";
    case RobustMeasure::mean:
      return "mean";
    case RobustMeasure::mean_plus_k_std:
      return "mean+" + number_text(k) + "std";
    case RobustMeasure::cvar:
      return "cvar:" + number_text(alpha);
  }
  return "?";
}

RobustObjectiveSpec parse_robust_measure(std::string_view text) {
  const std::string t(text);
  const auto refuse = [&](const std::string& why) {
    throw std::invalid_argument("robust '" + t + "'" + why +
                                " (accepted: worst-case, mean, mean+<k>std with k > 0, "
                                "cvar:<alpha> with 0 < alpha < 1)");
  };
  // A number that is the whole of `s` and finite, or refused.
  const auto number = [&](const std::string& s) {
    const std::optional<double> v = util::parse_double(s);
    if (!v || !std::isfinite(*v)) refuse(": '" + s + "' is not a number");
    return *v;
  };
  RobustObjectiveSpec spec;
  if (t == "worst-case") {
    spec.measure = RobustMeasure::worst_case;
  } else if (t == "mean") {
    spec.measure = RobustMeasure::mean;
  } else if (t.rfind("mean+", 0) == 0 && t.size() > 8 && t.substr(t.size() - 3) == "std") {
    spec.measure = RobustMeasure::mean_plus_k_std;
    spec.k = number(t.substr(5, t.size() - 8));
    if (!(spec.k > 0 && spec.k <= 100)) refuse(": k must be in (0, 100]");
  } else if (t.rfind("cvar:", 0) == 0) {
    spec.measure = RobustMeasure::cvar;
    spec.alpha = number(t.substr(5));
    if (!(spec.alpha > 0 && spec.alpha < 1)) refuse(": alpha must be in (0, 1)");
  } else {
    refuse(" is not a robust measure");
  }
  return spec;
}

}  // namespace flextune::tune
