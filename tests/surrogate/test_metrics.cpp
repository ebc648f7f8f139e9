// NMSE and Pearson r on cases computed by hand.
#include <flextune/surrogate/metrics.hpp>

#include "check.hpp"

#include <cmath>
#include <stdexcept>

using namespace flextune::surrogate;

int main() {
  // y = 1,2,3,4 (mean 2.5, Σ(y − ȳ)² = 5); ŷ = 1,2,3,5: Σ(y − ŷ)² = 1 → NMSE 0.2.
  // ŷ mean 2.75; Σ(y − ȳ)(ŷ − ŷ̄) = 6.5; Σ(ŷ − ŷ̄)² = 8.75 → r = 6.5/√43.75.
  const std::vector<double> y{1, 2, 3, 4}, yh{1, 2, 3, 5};
  CHECK_NEAR(nmse(y, yh), 0.2, 1e-15, 0);
  CHECK_NEAR(pearson_r(y, yh), 6.5 / std::sqrt(43.75), 1e-15, 0);
  // Perfect prediction; predicting the mean; an affine map has r = 1 but NMSE > 0.
  CHECK(nmse(y, y) == 0);
  CHECK_NEAR(pearson_r(y, y), 1.0, 1e-15, 0);
  CHECK_NEAR(nmse(y, {2.5, 2.5, 2.5, 2.5}), 1.0, 1e-15, 0);
  CHECK_NEAR(pearson_r(y, {2, 4, 6, 8}), 1.0, 1e-15, 0);
  CHECK_NEAR(nmse(y, {2, 4, 6, 8}), (1 + 4 + 9 + 16) / 5.0, 1e-15, 0);
  CHECK_NEAR(pearson_r(y, {4, 3, 2, 1}), -1.0, 1e-15, 0);
  // Misuse.
  CHECK_THROWS_WITH(nmse(y, {1, 2}), "4 targets but 2 predictions");
  CHECK_THROWS_WITH(nmse({1, 1}, {1, 2}), "constant");
  CHECK_THROWS_WITH(pearson_r(y, {1, 1, 1, 1}), "constant");
  CHECK_THROWS_WITH(pearson_r({1}, {1}), "at least 2");
  return flextune_test::report();
}
