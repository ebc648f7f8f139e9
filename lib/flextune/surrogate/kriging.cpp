#include <flextune/surrogate/kriging.hpp>
#include <flextune/util/number_text.hpp>

#include <nlopt.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

namespace flextune::surrogate {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
/// σ̂² is floored here (standardised targets): with every target equal it would be 0, and
/// the model would claim certainty everywhere.
constexpr double kMinVariance = 1e-10;
/// Below three observations the likelihood cannot place a length-scale; this one is used.
constexpr double kDefaultLengthScale = 1.0;
/// The fixed starts of the likelihood search: isotropic length-scales (inputs' unit), short,
/// medium and long, so that a fit does not depend on where the last one ended only.
constexpr double kStarts[] = {0.2, 0.8, 3.2};
/// The length-scales are chosen on at most this many observations (an even spread by
/// index), the prediction uses all: the likelihood search is O(N³) per evaluation and a few
/// hundred evaluations per fit, so at budgets of hundreds of runs it, not the oracle, took
/// the time (300 runs on three gains: over a minute; every measurement in docs/tuning.md
/// has at most 121 runs, so none is affected).
constexpr int kLikelihoodObservations = 150;

double matern52(double d2) {
  const double d = std::sqrt(5.0 * d2);
  return (1 + d + d * d / 3) * std::exp(-d);
}

double scaled_distance2(const double* a, const double* b, const double* inv_length, int n) {
  double d2 = 0;
  for (int i = 0; i < n; ++i) {
    const double u = (a[i] - b[i]) * inv_length[i];
    d2 += u * u;
  }
  return d2;
}

Eigen::MatrixXd correlation(const Eigen::MatrixXd& X, const Eigen::VectorXd& inv_length,
                            double nugget) {
  const Eigen::Index n = X.cols();
  const int d = static_cast<int>(X.rows());
  Eigen::MatrixXd R(n, n);
  for (Eigen::Index j = 0; j < n; ++j) {
    R(j, j) = 1 + nugget;
    for (Eigen::Index i = j + 1; i < n; ++i) {
      R(i, j) = R(j, i) = matern52(scaled_distance2(&X(0, i), &X(0, j), inv_length.data(), d));
    }
  }
  return R;
}

// The generalised-least-squares estimates given R's factor and the targets t.
struct Gls {
  Eigen::VectorXd r_inv1;  ///< R⁻¹ 1
  Eigen::VectorXd alpha;   ///< R⁻¹ (t − μ̂ 1)
  double mu = 0, variance = 0;
};
Gls gls(const Eigen::LLT<Eigen::MatrixXd>& llt, const Eigen::VectorXd& t) {
  Gls g;
  g.r_inv1 = llt.solve(Eigen::VectorXd::Ones(t.size()));
  g.mu = g.r_inv1.dot(t) / g.r_inv1.sum();
  const Eigen::VectorXd residual = t.array() - g.mu;
  g.alpha = llt.solve(residual);
  g.variance = std::max(kMinVariance, residual.dot(g.alpha) / static_cast<double>(t.size()));
  return g;
}

// What the likelihood search sees: the observations and standardised targets it is
// computed on, and the nugget.
struct LikelihoodData {
  const Eigen::MatrixXd* X;
  const Eigen::VectorXd* t;
  double nugget;
};

// −2 × the concentrated log-likelihood at log ℓ = theta; +∞ when R is not positive definite.
double deviance(const LikelihoodData& data, const double* theta) {
  const Eigen::MatrixXd& X = *data.X;
  const Eigen::Index d = X.rows();
  Eigen::VectorXd inv_length(d);
  for (Eigen::Index i = 0; i < d; ++i) inv_length(i) = std::exp(-theta[i]);
  const Eigen::LLT<Eigen::MatrixXd> llt(correlation(X, inv_length, data.nugget));
  if (llt.info() != Eigen::Success) return kInf;
  const double log_det = 2 * llt.matrixLLT().diagonal().array().log().sum();
  const double dev = static_cast<double>(X.cols()) * std::log(gls(llt, *data.t).variance) + log_det;
  return std::isfinite(dev) ? dev : kInf;
}

}  // namespace

void KrigingOptions::validate() const {
  if (!(nugget > 0 && nugget < 1)) {
    throw std::invalid_argument("kriging nugget = " + util::number_text(nugget) +
                                ": must be in (0, 1)");
  }
  if (!(min_length_scale > 0 && min_length_scale < max_length_scale &&
        std::isfinite(max_length_scale))) {
    throw std::invalid_argument("kriging length-scale bounds " +
                                util::number_text(min_length_scale) + ", " +
                                util::number_text(max_length_scale) +
                                ": need 0 < min_length_scale < max_length_scale < inf");
  }
  if (max_likelihood_evaluations < 10) {
    throw std::invalid_argument("kriging max_likelihood_evaluations = " +
                                std::to_string(max_likelihood_evaluations) + ": must be >= 10");
  }
}

void Kriging::factorise(const Eigen::VectorXd& length_scale) {
  length_scale_ = length_scale;
  const Eigen::VectorXd inv_length = length_scale.cwiseInverse();
  // A nugget that leaves R not positive definite in floating point is raised tenfold.
  double nugget = options_.nugget;
  Eigen::LLT<Eigen::MatrixXd> llt;
  for (int attempt = 0; attempt < 8; ++attempt, nugget *= 10) {
    llt.compute(correlation(X_, inv_length, nugget));
    if (llt.info() == Eigen::Success) break;
  }
  if (llt.info() != Eigen::Success) throw std::runtime_error("kriging: correlation not factorable");
  lower_ = llt.matrixL();
  Gls g = gls(llt, t_);
  r_inv1_ = std::move(g.r_inv1);
  alpha_ = std::move(g.alpha);
  one_r_inv_one_ = r_inv1_.sum();
  mu_ = g.mu;
  variance_ = g.variance;
}

void Kriging::fit(const Eigen::MatrixXd& X, const Eigen::VectorXd& y, const KrigingOptions& options,
                  bool warm_start) {
  options.validate();
  if (X.cols() < 1 || X.cols() != y.size() || X.rows() < 1 || X.rows() > 64) {
    throw std::invalid_argument("kriging fit: need 1..64 inputs and as many targets (" +
                                std::to_string(y.size()) + ") as observations (" +
                                std::to_string(X.cols()) + "), at least one");
  }
  if (!X.allFinite() || !y.allFinite()) {
    throw std::invalid_argument("kriging fit: inputs and targets must be finite");
  }
  const bool warm = warm_start && fitted() && X_.rows() == X.rows();
  const Eigen::VectorXd last = length_scale_;
  options_ = options;
  X_ = X;
  observations_ = static_cast<int>(X.cols());
  offset_ = y.mean();
  const double sd = std::sqrt((y.array() - offset_).square().mean());
  scale_ = sd > 0 ? sd : 1.0;
  t_ = (y.array() - offset_) / scale_;
  const auto d = static_cast<std::size_t>(X.rows());
  if (observations_ < 3) {
    factorise(Eigen::VectorXd::Constant(X.rows(), kDefaultLengthScale));
    // One or two observations say nothing of the variance: the targets' own unit.
    variance_ = std::max(variance_, 1.0);
    return;
  }
  // The likelihood on at most kLikelihoodObservations of them, evenly spread by index.
  Eigen::MatrixXd spread_X;
  Eigen::VectorXd spread_t;
  LikelihoodData data{&X_, &t_, options.nugget};
  if (observations_ > kLikelihoodObservations) {
    spread_X.resize(X.rows(), kLikelihoodObservations);
    spread_t.resize(kLikelihoodObservations);
    for (int k = 0; k < kLikelihoodObservations; ++k) {
      const Eigen::Index from = static_cast<Eigen::Index>(static_cast<long long>(k) *
                                                          observations_ / kLikelihoodObservations);
      spread_X.col(k) = X_.col(from);
      spread_t(k) = t_(from);
    }
    data = {&spread_X, &spread_t, options.nugget};
  }
  const auto objective = [](unsigned, const double* theta, double*, void* d) {
    return deviance(*static_cast<const LikelihoodData*>(d), theta);
  };
  std::vector<double> lo(d, std::log(options.min_length_scale)),
      hi(d, std::log(options.max_length_scale));
  std::vector<std::vector<double>> starts;
  if (warm) starts.emplace_back(last.data(), last.data() + last.size());
  for (double l : kStarts) starts.emplace_back(d, l);
  std::vector<double> best;
  double best_value = kInf;
  for (std::vector<double>& start : starts) {
    for (std::size_t i = 0; i < d; ++i) {
      start[i] = std::clamp(std::log(start[i]), lo[i], hi[i]);  // lengths to log lengths
    }
    nlopt::opt o(nlopt::LN_BOBYQA, static_cast<unsigned>(d));
    o.set_lower_bounds(lo);
    o.set_upper_bounds(hi);
    o.set_min_objective(objective, &data);
    o.set_maxeval(options.max_likelihood_evaluations);
    o.set_xtol_abs(1e-4);
    o.set_initial_step(0.5);
    double value = deviance(data, start.data());
    std::vector<double> theta = start;
    try {
      o.optimize(theta, value);
    } catch (const std::exception&) {
      // Roundoff-limited and forced stops keep the best point found, as elsewhere.
    }
    value = deviance(data, theta.data());
    if (value < best_value) best_value = value, best = theta;
  }
  Eigen::VectorXd length_scale = Eigen::VectorXd::Constant(X.rows(), kDefaultLengthScale);
  if (!best.empty()) {
    for (std::size_t i = 0; i < d; ++i)
      length_scale(static_cast<Eigen::Index>(i)) = std::exp(best[i]);
  }
  factorise(length_scale);
}

Kriging::Prediction Kriging::predict(const double* x) const {
  if (!fitted()) throw std::logic_error("Kriging::predict before fit");
  const Eigen::Index n = X_.cols();
  const int d = static_cast<int>(X_.rows());
  double inv_length[64];
  for (int i = 0; i < d; ++i) inv_length[i] = 1 / length_scale_(i);
  Eigen::VectorXd r(n);
  for (Eigen::Index k = 0; k < n; ++k)
    r(k) = matern52(scaled_distance2(x, &X_(0, k), inv_length, d));
  const double mean = mu_ + r.dot(alpha_);
  const Eigen::VectorXd v = lower_.triangularView<Eigen::Lower>().solve(r);
  const double u = 1 - r_inv1_.dot(r);
  const double s2 = variance_ * (1 - v.squaredNorm() + u * u / one_r_inv_one_);
  return {offset_ + scale_ * mean, scale_ * std::sqrt(std::max(0.0, s2))};
}

}  // namespace flextune::surrogate
