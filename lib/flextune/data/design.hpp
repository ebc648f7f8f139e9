// Space-filling designs on the unit cube [0, 1)^d, deterministic for a given seed on
// every platform (the generators below do not use <random>'s distributions, whose
// output the standard leaves to the implementation).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace flextune::data {

enum class DesignKind {
  lhs,     ///< Latin hypercube: each variable's n strata hit once; best of several by maximin
  sobol,   ///< Sobol' sequence (Joe–Kuo direction numbers), randomised by a digital shift
  random,  ///< independent uniform points
};

/// "lhs", "sobol", "random".
std::string design_name(DesignKind kind);
/// Inverse of design_name; throws std::invalid_argument naming the text.
DesignKind parse_design(const std::string& name);

/// Deterministic 64-bit generator (mt19937_64, whose output sequence the standard fixes)
/// with portable conversions.
class Rng {
 public:
  explicit Rng(std::uint64_t seed);
  std::uint64_t next();
  /// Uniform in [0, 1), 53 random bits.
  double uniform();
  /// Uniform integer in [0, n), n > 0, without modulo bias.
  std::uint64_t below(std::uint64_t n);

 private:
  std::uint64_t state_[312];
  int index_;
};

/// Largest dimension the built-in Sobol' direction numbers cover.
inline constexpr std::size_t kSobolMaxDimensions = 5;

/// Points `first` .. `first + n - 1` of the unscrambled Sobol' sequence in `dims` ≤ 5
/// dimensions, in Gray-code order (Antonov–Saleev), starting with the origin at index 0;
/// the same points as scipy.stats.qmc.Sobol(d, scramble=False). Exact dyadic rationals.
std::vector<std::vector<double>> sobol_points(std::size_t n, std::size_t dims,
                                              std::size_t first = 0);

/// n points of the design in [0, 1)^dims. For sobol the digital shift is drawn from
/// `seed` (a random XOR of all 32 bits per dimension, which keeps the net property);
/// throws std::invalid_argument for n = 0, dims = 0, or dims > 5 with sobol.
std::vector<std::vector<double>> unit_design(DesignKind kind, std::size_t n, std::size_t dims,
                                             std::uint64_t seed);

}  // namespace flextune::data
