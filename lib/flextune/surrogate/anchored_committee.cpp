#include <flextune/surrogate/anchored_committee.hpp>
#include <flextune/surrogate/scg.hpp>
#include <flextune/util/parallel_for.hpp>

#include <cmath>
#include <stdexcept>
#include <string>

namespace flextune::surrogate {

void AnchoredCommitteeOptions::validate() const {
  if (members < 2) {
    throw std::invalid_argument("members = " + std::to_string(members) +
                                ": must be >= 2 (the spread needs two)");
  }
  if (hidden.empty()) throw std::invalid_argument("hidden: at least one layer");
  for (int h : hidden) {
    if (h < 1 || h > kMaxLayerWidth) {
      throw std::invalid_argument("hidden layer of " + std::to_string(h) + ": must be in 1.." +
                                  std::to_string(kMaxLayerWidth));
    }
  }
  if (!(std::isfinite(anchor_weight) && anchor_weight > 0)) {
    throw std::invalid_argument("anchor_weight must be finite and > 0");
  }
  if (!(std::isfinite(prior_scale) && prior_scale > 0)) {
    throw std::invalid_argument("prior_scale must be finite and > 0");
  }
  if (max_iterations < 1) {
    throw std::invalid_argument("max_iterations = " + std::to_string(max_iterations) +
                                ": must be >= 1");
  }
}

namespace {

// ½ Σ r² + ½ λ |w − w0|², r = out − t, or min(out − t, 0) for a lower bound.
double anchored_loss(const Mlp& net, const Eigen::MatrixXd& X, const Eigen::VectorXd& t,
                     const std::vector<bool>& lower_bound, const Eigen::VectorXd& anchor,
                     double lambda, Eigen::VectorXd& grad) {
  Mlp::Cache cache;
  net.forward(X, cache);
  const Eigen::RowVectorXd& out = cache.a.back().row(0);
  Eigen::RowVectorXd r(out.size());
  for (Eigen::Index i = 0; i < out.size(); ++i) {
    const double d = out(i) - t(i);
    r(i) = lower_bound[static_cast<std::size_t>(i)] ? std::min(d, 0.0) : d;
  }
  net.backward(cache, r, grad);
  const Eigen::VectorXd dw = net.weights - anchor;
  grad += lambda * dw;
  return 0.5 * r.squaredNorm() + 0.5 * lambda * dw.squaredNorm();
}

}  // namespace

void AnchoredCommittee::fit(const Eigen::MatrixXd& X, const Eigen::VectorXd& y,
                            const std::vector<bool>& lower_bound,
                            const AnchoredCommitteeOptions& options, bool warm_start) {
  options.validate();
  if (X.cols() != y.size() || lower_bound.size() != static_cast<std::size_t>(y.size())) {
    throw std::invalid_argument("AnchoredCommittee::fit: X, y and lower_bound disagree in size");
  }
  double sum = 0, sum_sq = 0;
  int exact = 0;
  for (Eigen::Index i = 0; i < y.size(); ++i) {
    if (lower_bound[static_cast<std::size_t>(i)]) continue;
    sum += y(i);
    sum_sq += y(i) * y(i);
    ++exact;
  }
  if (exact == 0) throw std::invalid_argument("AnchoredCommittee::fit: no exact target");
  mean_ = sum / exact;
  const double var = exact > 1 ? (sum_sq - exact * mean_ * mean_) / (exact - 1) : 0.0;
  // One target, or all equal: unit scale (the anchors then set the spread in y's unit).
  scale_ = var > 1e-24 ? std::sqrt(var) : 1.0;
  const Eigen::VectorXd t = (y.array() - mean_) / scale_;

  std::vector<int> sizes = {static_cast<int>(X.rows())};
  sizes.insert(sizes.end(), options.hidden.begin(), options.hidden.end());
  sizes.push_back(1);
  const bool same_shape = warm_start && static_cast<int>(members_.size()) == options.members &&
                          members_.front().sizes() == sizes;
  if (!same_shape) {
    members_.assign(static_cast<std::size_t>(options.members), Mlp(sizes));
    anchors_.assign(members_.size(), Eigen::VectorXd());
    for (std::size_t k = 0; k < members_.size(); ++k) {
      members_[k].initialise(options.seed * 1000003ULL + k);
      members_[k].weights *= options.prior_scale;
      anchors_[k] = members_[k].weights;
    }
  }
  ScgOptions scg;
  scg.max_iterations = options.max_iterations;
  scg.gradient_tolerance = 1e-10;
  util::parallel_for(members_.size(), options.threads, [&](std::size_t k) {
    Mlp& net = members_[k];
    const auto f = [&](const Eigen::VectorXd& w, Eigen::VectorXd& grad) {
      net.weights = w;
      return anchored_loss(net, X, t, lower_bound, anchors_[k], options.anchor_weight, grad);
    };
    Eigen::VectorXd w = net.weights;
    (void)scg_minimize(f, w, scg);
    net.weights = w;
  });
}

AnchoredCommittee::Prediction AnchoredCommittee::predict(const double* x) const {
  if (members_.empty()) throw std::logic_error("AnchoredCommittee::predict before fit");
  double sum = 0, sum_sq = 0;
  for (const Mlp& net : members_) {
    const double o = net.evaluate(x, nullptr);
    sum += o;
    sum_sq += o * o;
  }
  const double n = static_cast<double>(members_.size());
  const double m = sum / n;
  const double var = std::max(0.0, (sum_sq - n * m * m) / (n - 1));
  return {mean_ + scale_ * m, scale_ * std::sqrt(var)};
}

}  // namespace flextune::surrogate
