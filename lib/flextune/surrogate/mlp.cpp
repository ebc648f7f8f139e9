#include <flextune/surrogate/mlp.hpp>

#include <flextune/data/design.hpp>

#include <cmath>
#include <stdexcept>
#include <string>

namespace flextune::surrogate {

Mlp::Mlp(std::vector<int> sizes) : sizes_(std::move(sizes)) {
  if (sizes_.size() < 2)
    throw std::invalid_argument("an MLP needs at least input and output sizes");
  for (std::size_t l = 0; l < sizes_.size(); ++l) {
    if (sizes_[l] < 1 || sizes_[l] > kMaxLayerWidth) {
      throw std::invalid_argument("MLP layer " + std::to_string(l) + " size " +
                                  std::to_string(sizes_[l]) + ": must be in 1.." +
                                  std::to_string(kMaxLayerWidth));
    }
  }
  if (sizes_.back() != 1) {
    throw std::invalid_argument("MLP output size " + std::to_string(sizes_.back()) +
                                ": must be 1 (a scalar criterion)");
  }
  Eigen::Index offset = 0;
  for (int l = 0; l < layers(); ++l) {
    offsets_.push_back(offset);
    offset += static_cast<Eigen::Index>(sizes_[l + 1]) * (sizes_[l] + 1);
  }
  parameter_count_ = offset;
  weights = Eigen::VectorXd::Zero(parameter_count_);
}

void Mlp::initialise(unsigned long long seed) {
  data::Rng rng(seed);
  for (int l = 0; l < layers(); ++l) {
    const int in = sizes_[l], out = sizes_[l + 1];
    const double limit = std::sqrt(6.0 / (in + out));
    for (Eigen::Index k = 0; k < static_cast<Eigen::Index>(in) * out; ++k) {
      weights[offsets_[l] + k] = limit * (2.0 * rng.uniform() - 1.0);
    }
    for (int k = 0; k < out; ++k) weights[offsets_[l] + in * out + k] = 0.0;
  }
}

void Mlp::forward(const Eigen::MatrixXd& X, Cache& cache) const {
  if (X.rows() != inputs()) {
    throw std::invalid_argument("MLP forward: batch has " + std::to_string(X.rows()) +
                                " rows, the network " + std::to_string(inputs()) + " inputs");
  }
  cache.a.resize(static_cast<std::size_t>(layers()) + 1);
  cache.a[0] = X;
  for (int l = 0; l < layers(); ++l) {
    const int in = sizes_[l], out = sizes_[l + 1];
    Eigen::Map<const Eigen::MatrixXd> W(weights.data() + offsets_[l], out, in);
    Eigen::Map<const Eigen::VectorXd> b(weights.data() + offsets_[l] + in * out, out);
    Eigen::MatrixXd& z = cache.a[l + 1];
    z.noalias() = W * cache.a[l];
    z.colwise() += b;
    if (l + 1 < layers()) z = z.unaryExpr([](double v) { return tanh_fast(v); });
  }
}

void Mlp::backward(const Cache& cache, const Eigen::RowVectorXd& delta_out,
                   Eigen::VectorXd& grad) const {
  grad.setZero(parameter_count_);
  cache.delta.resize(static_cast<std::size_t>(layers()));
  cache.delta.back() = delta_out;
  for (int l = layers() - 1; l >= 0; --l) {
    const int in = sizes_[l], out = sizes_[l + 1];
    Eigen::Map<const Eigen::MatrixXd> W(weights.data() + offsets_[l], out, in);
    Eigen::Map<Eigen::MatrixXd> gW(grad.data() + offsets_[l], out, in);
    Eigen::Map<Eigen::VectorXd> gb(grad.data() + offsets_[l] + in * out, out);
    const Eigen::MatrixXd& delta = cache.delta[static_cast<std::size_t>(l)];  // out × N
    gW.noalias() = delta * cache.a[l].transpose();
    gb = delta.rowwise().sum();
    if (l > 0) {
      // tanh' = 1 − a².
      Eigen::MatrixXd& below = cache.delta[static_cast<std::size_t>(l - 1)];
      below.noalias() = W.transpose() * delta;
      below.array() *= 1.0 - cache.a[l].array().square();
    }
  }
}

void Mlp::jacobian(const Cache& cache, Eigen::MatrixXd& J) const {
  const Eigen::Index n = cache.a[0].cols();
  J.resize(n, parameter_count_);
  // Back-propagate a unit output sensitivity for every pattern at once, then form the
  // per-pattern outer products column by column.
  Eigen::MatrixXd delta = Eigen::MatrixXd::Ones(1, n);
  for (int l = layers() - 1; l >= 0; --l) {
    const int in = sizes_[l], out = sizes_[l + 1];
    Eigen::Map<const Eigen::MatrixXd> W(weights.data() + offsets_[l], out, in);
    for (int i = 0; i < in; ++i) {
      for (int o = 0; o < out; ++o) {
        J.col(offsets_[l] + static_cast<Eigen::Index>(i) * out + o) =
            (delta.row(o).array() * cache.a[l].row(i).array()).transpose();
      }
    }
    for (int o = 0; o < out; ++o) J.col(offsets_[l] + in * out + o) = delta.row(o).transpose();
    if (l > 0) {
      Eigen::MatrixXd next = W.transpose() * delta;
      delta = (next.array() * (1.0 - cache.a[l].array().square())).matrix();
    }
  }
}

double Mlp::evaluate(const double* x, double* dout_dx) const {
  // Activations of every layer on the stack (the gradient needs them); the widest net
  // allowed keeps this at a few kB.
  constexpr int kMaxLayers = 8;
  const int L = layers();
  if (L > kMaxLayers) {
    throw std::invalid_argument("MLP evaluate: at most 8 weight layers");
  }
  double act[kMaxLayers][kMaxLayerWidth];
  const double* w = weights.data();
  const double* in_act = x;
  double out_value = 0;
  for (int l = 0; l < L; ++l) {
    const int in = sizes_[l], out = sizes_[l + 1];
    const double* W = w + offsets_[l];
    const double* b = W + in * out;
    double* z = act[l];
    for (int o = 0; o < out; ++o) z[o] = b[o];
    for (int i = 0; i < in; ++i) {
      const double xi = in_act[i];
      const double* col = W + i * out;
      for (int o = 0; o < out; ++o) z[o] += col[o] * xi;
    }
    if (l + 1 < L) {
      for (int o = 0; o < out; ++o) z[o] = tanh_fast(z[o]);
    } else {
      out_value = z[0];
    }
    in_act = z;
  }
  if (dout_dx) {
    double d0[kMaxLayerWidth], d1[kMaxLayerWidth];
    double* delta = d0;
    double* next = d1;
    delta[0] = 1.0;
    for (int l = L - 1; l >= 0; --l) {
      const int in = sizes_[l], out = sizes_[l + 1];
      const double* W = w + offsets_[l];
      const double* below = l > 0 ? act[l - 1] : nullptr;
      for (int i = 0; i < in; ++i) {
        const double* col = W + i * out;
        double s = 0;
        for (int o = 0; o < out; ++o) s += col[o] * delta[o];
        next[i] = l > 0 ? s * (1.0 - below[i] * below[i]) : s;
      }
      std::swap(delta, next);
    }
    for (int i = 0; i < inputs(); ++i) dout_dx[i] = delta[i];
  }
  return out_value;
}

}  // namespace flextune::surrogate
