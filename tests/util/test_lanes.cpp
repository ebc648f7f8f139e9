// util/lanes.hpp: the element-wise helpers give a pack the bits they give a double, and
// fast_log/fast_exp are accurate over the range the step-size controller uses them on
// (x from 1e-300 to 1e300 for ln x, |y| ≤ 700 for e^y: both within 1e-13 relative).
#include <flextune/util/lanes.hpp>

#include "check.hpp"

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

using namespace flextune;
using lanes::Doubles;
using lanes::Mask;

int main() {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> exponent(-300, 300), unit(-1, 1);
  double worst_log = 0, worst_exp = 0;
  int differ = 0;
  for (int round = 0; round < 2000; ++round) {
    Doubles x, y;
    for (int l = 0; l < lanes::kLanes; ++l) {
      x[l] = std::pow(10.0, exponent(rng)) * (1 + 0.5 * unit(rng));
      y[l] = 700 * unit(rng);
    }
    const Doubles lx = lanes::fast_log(x), ey = lanes::fast_exp(y);
    for (int l = 0; l < lanes::kLanes; ++l) {
      const double ls = lanes::fast_log(x[l]), es = lanes::fast_exp(y[l]);
      differ += (ls != lx[l]) + (es != ey[l]);
      const double ref = std::log(x[l]);
      worst_log = std::max(worst_log, std::fabs(ls - ref) / std::max(1.0, std::fabs(ref)));
      worst_exp = std::max(worst_exp, std::fabs(es / std::exp(y[l]) - 1));
    }
  }
  std::printf(
      "fast_log worst %.3e (relative, absolute below 1), fast_exp worst %.3e; %d lanes differ "
      "from the scalar\n",
      worst_log, worst_exp, differ);
  CHECK(differ == 0);
  CHECK(worst_log < 1e-13);  // measured 8.4e-15
  CHECK(worst_exp < 1e-13);  // measured 5.7e-14
  CHECK(lanes::fast_log(1.0) == 0);
  CHECK(lanes::fast_exp(0.0) == 1);

  // select, max_of (std::fmax's choice, NaN included), abs.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double a[] = {1.0, -2.0, nan, 3.0, -0.0, 5.0, nan, -7.0};
  const double b[] = {2.0, -3.0, 1.0, nan, 0.0, 5.0, nan, 7.0};
  Doubles va, vb;
  for (int l = 0; l < lanes::kLanes; ++l) {
    va[l] = a[l];
    vb[l] = b[l];
  }
  const Doubles m = lanes::max_of(va, vb), s = lanes::select(va > vb, va, vb), v = lanes::abs(va);
  for (int l = 0; l < lanes::kLanes; ++l) {
    const double fm = std::fmax(a[l], b[l]);
    CHECK((std::isnan(fm) && std::isnan(m[l])) || fm == m[l]);
    CHECK(lanes::max_of(a[l], b[l]) == m[l] || (std::isnan(m[l]) && std::isnan(fm)));
    const double sel = a[l] > b[l] ? a[l] : b[l];
    CHECK((std::isnan(sel) && std::isnan(s[l])) || sel == s[l]);
    CHECK(std::signbit(v[l]) == false);
    CHECK((std::isnan(a[l]) && std::isnan(v[l])) || v[l] == std::fabs(a[l]));
  }
  return flextune_test::report();
}
