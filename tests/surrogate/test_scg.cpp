// SCG on a strictly convex quadratic E = ½ wᵀAw − bᵀw: conjugate directions reach the
// minimiser A⁻¹b in about n iterations (exactly n in exact arithmetic without the λ
// term); also a non-quadratic check (Rosenbrock) and option validation.
#include <flextune/data/design.hpp>
#include <flextune/surrogate/scg.hpp>

#include "check.hpp"

#include <cmath>
#include <cstdio>

using namespace flextune::surrogate;

int main() {
  const unsigned long long seed = 31;
  std::printf("seed %llu\n", seed);
  for (int n : {2, 10, 30}) {
    flextune::data::Rng rng(seed + static_cast<unsigned long long>(n));
    Eigen::MatrixXd R(n, n);
    for (int i = 0; i < R.size(); ++i) R.data()[i] = rng.uniform() - 0.5;
    // Eigenvalues in [1, 10] (condition number 10).
    Eigen::HouseholderQR<Eigen::MatrixXd> qr(R);
    const Eigen::MatrixXd Q = qr.householderQ();
    Eigen::VectorXd eig(n);
    for (int i = 0; i < n; ++i) eig[i] = 1.0 + 9.0 * i / std::max(1, n - 1);
    const Eigen::MatrixXd A = Q * eig.asDiagonal() * Q.transpose();
    Eigen::VectorXd b(n);
    for (int i = 0; i < n; ++i) b[i] = rng.uniform() - 0.5;
    const Eigen::VectorXd w_star = A.ldlt().solve(b);
    const ValueAndGradient f = [&](const Eigen::VectorXd& w, Eigen::VectorXd& g) {
      g = A * w - b;
      return 0.5 * w.dot(A * w) - b.dot(w);
    };
    Eigen::VectorXd w = Eigen::VectorXd::Zero(n);
    ScgOptions o;
    o.gradient_tolerance = 1e-11;
    o.max_iterations = 10 * n;
    const ScgSummary s = scg_minimize(f, w, o);
    std::printf("n = %d: %d iterations, |w - w*| = %.2e, %s\n", n, s.iterations,
                (w - w_star).norm(), to_string(s.termination).c_str());
    CHECK(s.termination == ScgTermination::gradient_tolerance);
    CHECK((w - w_star).norm() <= 1e-10);
    CHECK(s.iterations <= n + 6);
  }

  // Rosenbrock: not quadratic, needs the λ mechanism and restarts.
  {
    const ValueAndGradient f = [](const Eigen::VectorXd& w, Eigen::VectorXd& g) {
      const double x = w[0], y = w[1];
      g.resize(2);
      g[0] = -2 * (1 - x) - 400 * x * (y - x * x);
      g[1] = 200 * (y - x * x);
      return (1 - x) * (1 - x) + 100 * (y - x * x) * (y - x * x);
    };
    Eigen::VectorXd w(2);
    w << -1.2, 1.0;
    ScgOptions o;
    o.max_iterations = 5000;
    o.gradient_tolerance = 1e-10;
    const ScgSummary s = scg_minimize(f, w, o);
    CHECK_NEAR(w[0], 1.0, 0, 1e-7);
    CHECK_NEAR(w[1], 1.0, 0, 1e-7);
    CHECK(s.final_value < 1e-14);
  }

  // A callback stops the run; the summary says so.
  {
    const ValueAndGradient f = [](const Eigen::VectorXd& w, Eigen::VectorXd& g) {
      g = w;
      return 0.5 * w.squaredNorm();
    };
    Eigen::VectorXd w = Eigen::VectorXd::Ones(4);
    const ScgSummary s = scg_minimize(f, w, ScgOptions{},
                                      [](int k, const Eigen::VectorXd&, double) { return k < 1; });
    CHECK(s.termination == ScgTermination::stopped_by_callback);
  }

  ScgOptions bad;
  bad.sigma = -1;
  CHECK_THROWS_WITH(bad.validate(), "invalid SCG option sigma = -1: must be in (0, 1e-2]");
  Eigen::VectorXd w = Eigen::VectorXd::Zero(2);
  CHECK_THROWS_WITH(scg_minimize(
                        [](const Eigen::VectorXd& x, Eigen::VectorXd& g) {
                          g = x;
                          return 0.0;
                        },
                        w, bad),
                    "sigma");
  return flextune_test::report();
}
