// Composite Gauss–Legendre quadrature on [a, b] for the tests (independent of the
// closed forms the library uses).
#pragma once

#include <cmath>
#include <functional>

namespace flextune_test {

/// ∫_a^b f with `panels` panels of 5-point Gauss–Legendre (exact to degree 9 per panel).
inline double integrate(const std::function<double(double)>& f, double a, double b,
                        int panels = 200) {
  static const double x[5] = {0.0, -0.5384693101056831, 0.5384693101056831, -0.9061798459386640,
                              0.9061798459386640};
  static const double w[5] = {0.5688888888888889, 0.4786286704993665, 0.4786286704993665,
                              0.2369268850561891, 0.2369268850561891};
  const double h = (b - a) / panels;
  double sum = 0;
  for (int p = 0; p < panels; ++p) {
    const double mid = a + (p + 0.5) * h;
    for (int k = 0; k < 5; ++k) sum += w[k] * f(mid + 0.5 * h * x[k]);
  }
  return 0.5 * h * sum;
}

}  // namespace flextune_test
