// Ordinary kriging (surrogate/kriging.hpp) against the textbook formulas computed here
// independently (full inverses, no Cholesky): the prediction and its standard error, the
// concentrated likelihood at its maximum, exact interpolation, few observations, bad input.
#include <flextune/surrogate/kriging.hpp>

#include "../check.hpp"

#include <cmath>
#include <vector>

using namespace flextune;

namespace {

double matern52(double d) {
  const double a = std::sqrt(5.0) * d;
  return (1 + a + a * a / 3) * std::exp(-a);
}

double distance(const Eigen::VectorXd& a, const Eigen::VectorXd& b, const Eigen::VectorXd& l) {
  return (a - b).cwiseQuotient(l).norm();
}

// The kriging equations written out (Sacks, Welch, Mitchell & Wynn 1989; Jones, Schonlau &
// Welch 1998, eqs. 3-5), with the nugget on R's diagonal.
struct Reference {
  Eigen::MatrixXd X;
  Eigen::VectorXd y, l;
  double nugget;
  Eigen::MatrixXd R_inv;
  double mu = 0, variance = 0, log_det = 0;

  Reference(const Eigen::MatrixXd& x, const Eigen::VectorXd& t, const Eigen::VectorXd& length,
            double g)
      : X(x), y(t), l(length), nugget(g) {
    const Eigen::Index n = X.cols();
    Eigen::MatrixXd R(n, n);
    for (Eigen::Index i = 0; i < n; ++i)
      for (Eigen::Index j = 0; j < n; ++j)
        R(i, j) = matern52(distance(X.col(i), X.col(j), l)) + (i == j ? nugget : 0.0);
    R_inv = R.inverse();
    const Eigen::VectorXd one = Eigen::VectorXd::Ones(n);
    mu = one.dot(R_inv * y) / one.dot(R_inv * one);
    const Eigen::VectorXd e = y - mu * one;
    variance = e.dot(R_inv * e) / static_cast<double>(n);
    log_det = std::log(R.determinant());
  }
  double deviance() const { return static_cast<double>(X.cols()) * std::log(variance) + log_det; }
  Eigen::VectorXd r(const Eigen::VectorXd& x) const {
    Eigen::VectorXd v(X.cols());
    for (Eigen::Index k = 0; k < X.cols(); ++k) v(k) = matern52(distance(x, X.col(k), l));
    return v;
  }
  double mean(const Eigen::VectorXd& x) const {
    const Eigen::VectorXd one = Eigen::VectorXd::Ones(X.cols());
    return mu + r(x).dot(R_inv * (y - mu * one));
  }
  double std_error(const Eigen::VectorXd& x) const {
    const Eigen::VectorXd one = Eigen::VectorXd::Ones(X.cols());
    const Eigen::VectorXd rx = r(x);
    const double u = 1 - one.dot(R_inv * rx);
    return std::sqrt(variance * (1 - rx.dot(R_inv * rx) + u * u / one.dot(R_inv * one)));
  }
};

// 14 points in [−1, 1]² (a scrambled lattice) of f = sin(3 x₁) + x₂², unequal scales.
void data_2d(Eigen::MatrixXd& X, Eigen::VectorXd& y) {
  const int n = 14;
  X.resize(2, n);
  y.resize(n);
  for (int k = 0; k < n; ++k) {
    X(0, k) = -1 + 2 * std::fmod(0.5 + k * 0.618034, 1.0);
    X(1, k) = -1 + 2 * (k + 0.5) / n;
    y(k) = std::sin(3 * X(0, k)) + X(1, k) * X(1, k);
  }
}

std::vector<Eigen::VectorXd> probes() {
  std::vector<Eigen::VectorXd> p;
  for (const auto& xy : {std::pair{0.1, 0.2}, {-0.73, 0.9}, {0.95, -0.95}, {-0.2, -0.41}}) {
    Eigen::VectorXd v(2);
    v << xy.first, xy.second;
    p.push_back(v);
  }
  return p;
}

// Mean and standard error at new points as the equations give them with the fitted
// length-scales: the Cholesky solves and the standardisation change nothing but rounding
// (measured on this data: relative agreement 1.9e-14 in the mean, 1.1e-12 in the error,
// 9e-16 in σ̂²; the tolerances are those times ~10).
void predicts_as_the_equations() {
  Eigen::MatrixXd X;
  Eigen::VectorXd y;
  data_2d(X, y);
  surrogate::Kriging k;
  const surrogate::KrigingOptions o;
  k.fit(X, y, o, false);
  const Reference ref(X, y, k.length_scales(), o.nugget);
  CHECK_NEAR(k.process_variance(), ref.variance, 1e-14, 0);
  for (const Eigen::VectorXd& x : probes()) {
    const auto p = k.predict(x.data());
    CHECK_NEAR(p.mean, ref.mean(x), 2e-13, 0);
    CHECK_NEAR(p.std, ref.std_error(x), 1e-11, 0);
  }
}

// The fitted length-scales maximise the concentrated likelihood: the deviance there is
// below the deviance 10 % away along each length-scale, and below every fixed start's.
void maximises_the_likelihood() {
  Eigen::MatrixXd X;
  Eigen::VectorXd y;
  data_2d(X, y);
  surrogate::Kriging k;
  const surrogate::KrigingOptions o;
  k.fit(X, y, o, false);
  const Eigen::VectorXd l = k.length_scales();
  // sin(3 x₁) varies faster than x₂²: the fitted scales say so.
  CHECK(l(0) < l(1));
  const double d = Reference(X, y, l, o.nugget).deviance();
  for (int i = 0; i < 2; ++i) {
    for (double f : {1.1, 1 / 1.1}) {
      Eigen::VectorXd m = l;
      m(i) = std::clamp(m(i) * f, o.min_length_scale, o.max_length_scale);
      CHECK(d <= Reference(X, y, m, o.nugget).deviance() + 1e-9 * std::fabs(d));
    }
  }
  for (double start : {0.2, 0.8, 3.2}) {
    CHECK(d <= Reference(X, y, Eigen::VectorXd::Constant(2, start), o.nugget).deviance());
  }
  // A warm start adds its start to the fixed ones: never a worse fit.
  surrogate::Kriging warm = k;
  warm.fit(X, y, o, true);
  CHECK(Reference(X, y, warm.length_scales(), o.nugget).deviance() <= d + 1e-12 * std::fabs(d));
  // A fit depends on its data alone: the same data, the same model, bit for bit.
  surrogate::Kriging again;
  again.fit(X, y, o, false);
  for (const Eigen::VectorXd& x : probes()) {
    CHECK(again.predict(x.data()).mean == k.predict(x.data()).mean);
    CHECK(again.predict(x.data()).std == k.predict(x.data()).std);
  }
}

// Exact at the observations (error ~0), uncertain between and beyond them.
void interpolates() {
  Eigen::MatrixXd X(1, 5);
  X << -1, -0.5, 0.0, 0.2, 1.0;
  Eigen::VectorXd y(5);
  y << 1.0, 0.2, -0.3, 0.1, 2.0;
  surrogate::Kriging k;
  k.fit(X, y, {}, false);
  const double sigma = std::sqrt(k.process_variance());
  for (int i = 0; i < 5; ++i) {
    const auto p = k.predict(&X(0, i));
    CHECK_NEAR(p.mean, y(i), 0, 1e-5);
    CHECK(p.std < 1e-3 * sigma);
  }
  const double wide_gap = 0.6, narrow_gap = 0.1;
  CHECK(k.predict(&wide_gap).std > 3 * k.predict(&narrow_gap).std);
}

// One observation: its value everywhere, exact there, and the target's unit as the prior
// error away from it (no variance can be estimated from one value).
void one_observation() {
  Eigen::MatrixXd X(1, 1);
  X << 0.25;
  Eigen::VectorXd y(1);
  y << 3.5;
  surrogate::Kriging k;
  k.fit(X, y, {}, false);
  const double far = -1;
  CHECK_NEAR(k.predict(&X(0, 0)).mean, 3.5, 0, 1e-12);
  CHECK(k.predict(&X(0, 0)).std < 1e-3);
  CHECK_NEAR(k.predict(&far).mean, 3.5, 0, 1e-9);
  CHECK(k.predict(&far).std > 1.0);
}

// Beyond 150 observations the length-scales come from an even spread of 150 of them, the
// predictor from all: it reproduces every one of 200 observations.
void many_observations() {
  const int n = 200;
  Eigen::MatrixXd X(2, n);
  Eigen::VectorXd y(n);
  for (int k = 0; k < n; ++k) {
    X(0, k) = -1 + 2 * std::fmod(0.5 + k * 0.618034, 1.0);
    X(1, k) = -1 + 2 * (k + 0.5) / n;
    // A smooth trend and a ripple of 0.01 that only the observation itself knows: a model
    // built on a subset of them would miss the others by about that much.
    y(k) = std::sin(3 * X(0, k)) + X(1, k) * X(1, k) + 0.01 * std::sin(1000.0 * k);
  }
  surrogate::Kriging k;
  k.fit(X, y, {}, false);
  double worst = 0;
  for (int i = 0; i < n; ++i) worst = std::max(worst, std::fabs(k.predict(&X(0, i)).mean - y(i)));
  // Measured: 1.4e-4 (the nugget, raised where R is nearly singular, smooths a little).
  CHECK(worst < 1e-3);
}

void bad_input() {
  Eigen::MatrixXd X(1, 3);
  X << -1, 0, 1;
  Eigen::VectorXd y(3);
  y << 1, 2, 3;
  surrogate::Kriging k;
  surrogate::KrigingOptions o;
  o.nugget = 0;
  CHECK_THROWS_WITH(k.fit(X, y, o, false), "kriging nugget = 0: must be in (0, 1)");
  o = {};
  o.min_length_scale = 5;
  o.max_length_scale = 1;
  CHECK_THROWS_WITH(k.fit(X, y, o, false), "need 0 < min_length_scale < max_length_scale");
  o = {};
  o.max_likelihood_evaluations = 3;
  CHECK_THROWS_WITH(k.fit(X, y, o, false), "max_likelihood_evaluations = 3: must be >= 10");
  Eigen::VectorXd short_y(2);
  short_y << 1, 2;
  CHECK_THROWS_WITH(k.fit(X, short_y, {}, false), "as many targets (2) as observations (3)");
  y(1) = NAN;
  CHECK_THROWS_WITH(k.fit(X, y, {}, false), "must be finite");
  CHECK(!k.fitted());
  const double x = 0;
  CHECK_THROWS_WITH(k.predict(&x), "predict before fit");
}

}  // namespace

int main() {
  predicts_as_the_equations();
  maximises_the_likelihood();
  interpolates();
  one_observation();
  many_observations();
  bad_input();
  return flextune_test::report();
}
