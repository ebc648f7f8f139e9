// The uncertainty set of robust tuning (DESIGN §10): ranges of the payload and of plant
// parameters, the samples drawn from them, and the robust measures that fold the
// per-sample objectives J_i into one number.
#pragma once

#include <flextune/plant/arm.hpp>

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace flextune::tune {

/// One uncertain quantity and its range. The name is "payload_kg" (the task's payload) or a
/// plant symbol of DESIGN §1: L, EI, rho, Jh, bv, ku, Jt, zeta.
struct UncertainParameter {
  std::string name;
  double lower = 0, upper = 0;  ///< the range, lower < upper, in the parameter's unit
};

/// The names an uncertain parameter may have, payload_kg first.
const std::vector<std::string>& uncertain_parameter_names();

/// How the set is sampled.
enum class Sampling {
  grid,   ///< n points per parameter, ends included, n = ⌈M^(1/d)⌉ (so n^d ≥ M samples)
  lhs,    ///< Latin hypercube of M points (data::unit_design, maximin of several)
  sobol,  ///< M points of a digitally shifted Sobol' sequence (at most 5 parameters)
};
/// "grid", "lhs", "sobol".
std::string_view sampling_name(Sampling sampling);
/// Throws std::invalid_argument naming the text and the accepted names.
Sampling parse_sampling(std::string_view name);

/// Samples of the set are at most this many (each candidate gain costs one oracle run per
/// sample).
inline constexpr int kMaxUncertaintySamples = 1000;

struct UncertaintySet {
  std::vector<UncertainParameter> parameters;
  /// Grid by default: on one parameter it holds both ends, where the worst case usually is,
  /// and its mean is the midpoint rule's (measured against LHS on benchmarks/robust_tune's
  /// choice seed: docs/tuning.md).
  Sampling sampling = Sampling::grid;
  /// M; 0: 10 × the number of parameters (SDO's rule of thumb).
  int samples = 0;
  bool corners = false;    ///< add the 2^d corners of the box (d ≤ 10)
  std::uint64_t seed = 1;  ///< of the LHS and the Sobol' shift

  bool empty() const { return parameters.empty(); }
  /// Throws std::invalid_argument naming the parameter, its value and the rule.
  void validate() const;
};

/// The set with its automatic sample count (samples = 0) resolved for a measure: 10 per
/// parameter, except CVaR_α on a one-parameter grid, which takes the least M ≥ 10 with
/// (1 − α)(M − 1) whole (11 for α = 0.8), up to 20: then its worst ⌈(1 − α)M⌉ points span
/// the top (1 − α) of the range, as on the 26-point verification grid, and the set's CVaR
/// is the one the answer is judged by (measured, benchmarks/robust_tune --seed 7, CVaR_0.8
/// task 2: 1.57 % regret against the dense optimum with 10, whose worst 2 span a ninth).
struct RobustObjectiveSpec;
UncertaintySet with_automatic_samples(UncertaintySet set, const RobustObjectiveSpec& spec);

/// The set's points, each one value per parameter in `parameters` order: the design, then
/// the corners not already in it.
std::vector<std::vector<double>> sample_points(const UncertaintySet& set);

/// The arm and payload at a point of the set (`nominal` with the point's values set);
/// throws std::invalid_argument naming the parameter when a value is outside its physical
/// range (plant::ArmParams::validate()).
struct PlantPoint {
  plant::ArmParams arm;
  double payload_kg = 0;
};
PlantPoint plant_at(const plant::ArmParams& nominal, double nominal_payload_kg,
                    const std::vector<UncertainParameter>& parameters,
                    const std::vector<double>& point);

/// How the per-sample objectives J_1..J_M are folded into the robust objective.
enum class RobustMeasure {
  worst_case,       ///< max_i J_i
  mean,             ///< (1/M) Σ J_i
  mean_plus_k_std,  ///< mean + k · std (the population standard deviation)
  cvar,             ///< CVaR_α: the mean of the worst ⌈(1 − α) M⌉ values
};

struct RobustObjectiveSpec {
  RobustMeasure measure = RobustMeasure::worst_case;
  double k = 2;        ///< mean_plus_k_std's k, > 0
  double alpha = 0.8;  ///< cvar's α, in (0, 1)

  /// Folds the values (each finite); throws std::invalid_argument for none.
  double aggregate(const std::vector<double>& values) const;
  /// CVaR's share of m values, ⌈(1 − α) m⌉ in 1..m.
  std::size_t cvar_count(std::size_t m) const;
  /// The least count in [from, to] whose worst ⌈(1 − α)N⌉ grid points span exactly the top
  /// (1 − α) of the range — (1 − α)(N − 1) whole — or `fallback` when none is.
  int cvar_grid_count(int from, int to, int fallback) const;
  /// "worst-case", "mean", "mean+2std", "cvar:0.8" (the study file's spelling).
  std::string name() const;
  /// Throws std::invalid_argument when k (mean + k·std) is outside (0, 100] or α (CVaR)
  /// outside (0, 1), NaN included.
  void validate() const;
};
/// Parses "worst-case", "mean", "mean+<k>std" (k > 0) or "cvar:<α>" (0 < α < 1); throws
/// std::invalid_argument naming the text and the accepted forms.
RobustObjectiveSpec parse_robust_measure(std::string_view text);

}  // namespace flextune::tune
