// Space-filling designs: the generator's reference value, Sobol' points against the
// published sequence, the net and Latin-hypercube stratification properties, and
// determinism per seed.
#include <flextune/data/design.hpp>

#include "check.hpp"

#include <cmath>
#include <cstdio>
#include <set>
#include <stdexcept>
#include <vector>

using namespace flextune::data;

namespace {

// Every 1-D projection of the points hits each of the n strata [k/n, (k+1)/n) once.
bool stratified(const std::vector<std::vector<double>>& p) {
  const std::size_t n = p.size();
  for (std::size_t d = 0; d < p[0].size(); ++d) {
    std::set<long> strata;
    for (const auto& x : p) {
      if (!(x[d] >= 0 && x[d] < 1)) return false;
      strata.insert(static_cast<long>(std::floor(x[d] * static_cast<double>(n))));
    }
    if (strata.size() != n) return false;
  }
  return true;
}

}  // namespace

int main() {
  // [rand.predef]: the 10000th output of a default-seeded mt19937_64.
  {
    Rng rng(5489);
    std::uint64_t x = 0;
    for (int i = 0; i < 10000; ++i) x = rng.next();
    CHECK(x == 9981545732273789042ULL);
    Rng r2(7);
    for (int i = 0; i < 1000; ++i) {
      const double u = r2.uniform();
      CHECK(u >= 0 && u < 1);
      CHECK(r2.below(3) < 3);
    }
    CHECK_THROWS(r2.below(0), std::invalid_argument);
  }

  // Sobol' (Joe–Kuo), Gray-code order: the first eight points in five dimensions, as
  // scipy.stats.qmc.Sobol(5, scramble=False) gives them.
  {
    const double expected[8][5] = {{0, 0, 0, 0, 0},
                                   {0.5, 0.5, 0.5, 0.5, 0.5},
                                   {0.75, 0.25, 0.25, 0.25, 0.75},
                                   {0.25, 0.75, 0.75, 0.75, 0.25},
                                   {0.375, 0.375, 0.625, 0.875, 0.375},
                                   {0.875, 0.875, 0.125, 0.375, 0.875},
                                   {0.625, 0.125, 0.875, 0.625, 0.625},
                                   {0.125, 0.625, 0.375, 0.125, 0.125}};
    const auto p = sobol_points(8, 5);
    for (int i = 0; i < 8; ++i) {
      for (int d = 0; d < 5; ++d) CHECK(p[i][d] == expected[i][d]);
    }
    // Starting later gives the same points (the generator jumps by Gray code).
    const auto q = sobol_points(5, 5, 3);
    for (int i = 0; i < 5; ++i) CHECK(q[i] == p[i + 3]);
    // (0, m, 1)-net in each coordinate: the first 2^m points stratify every axis.
    for (int m = 1; m <= 10; ++m) CHECK(stratified(sobol_points(std::size_t{1} << m, 5)));
    CHECK_THROWS_WITH(sobol_points(4, 6), "dimensions");
    // The digital shift keeps that property and depends on the seed.
    const auto s1 = unit_design(DesignKind::sobol, 256, 5, 1);
    const auto s2 = unit_design(DesignKind::sobol, 256, 5, 2);
    CHECK(stratified(s1));
    CHECK(stratified(s2));
    CHECK(s1 != s2);
    CHECK(s1 == unit_design(DesignKind::sobol, 256, 5, 1));
  }

  // Latin hypercube: stratified for any n, deterministic per seed.
  for (std::size_t n : {1u, 2u, 7u, 220u, 1000u}) {
    const auto a = unit_design(DesignKind::lhs, n, 5, 42);
    CHECK(a.size() == n);
    CHECK(stratified(a));
    CHECK(a == unit_design(DesignKind::lhs, n, 5, 42));
    if (n > 1) CHECK(a != unit_design(DesignKind::lhs, n, 5, 43));
  }

  // Random: in the cube, deterministic per seed.
  {
    const auto a = unit_design(DesignKind::random, 500, 3, 9);
    CHECK(a == unit_design(DesignKind::random, 500, 3, 9));
    CHECK(a != unit_design(DesignKind::random, 500, 3, 10));
    for (const auto& x : a) {
      for (double v : x) CHECK(v >= 0 && v < 1);
    }
  }

  CHECK(parse_design("sobol") == DesignKind::sobol);
  CHECK(design_name(DesignKind::lhs) == "lhs");
  CHECK_THROWS_WITH(parse_design("grid"), "unknown design 'grid'");
  CHECK_THROWS(unit_design(DesignKind::lhs, 0, 5, 1), std::invalid_argument);
  return flextune_test::report();
}
