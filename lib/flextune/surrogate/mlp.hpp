// A multilayer perceptron: tanh hidden layers, one linear output with bias (DESIGN §5,
// the chapter's Fig. 9 is sizes {5, 5, 7, 1}). Generic: it maps scaled vectors to a
// scalar and knows nothing of what they mean.
//
// Weights live in one flat vector, layer by layer: W_l (out × in, column-major) then b_l,
// so optimisers see a plain parameter vector.
#pragma once

#include <Eigen/Dense>

#include <cmath>

#include <vector>

namespace flextune::surrogate {

/// Widest layer the allocation-free single-pattern evaluation supports.
inline constexpr int kMaxLayerWidth = 256;

/// tanh through one exp: (1 − e^(−2|x|)) / (1 + e^(−2|x|)) with the sign of x, and its
/// Taylor series below |x| = 1e-4 where that form would cancel. Within a few ulp of
/// std::tanh and about twice as fast (glibc's tanh goes through expm1 and branches);
/// the hidden units are most of the cost of a prediction. Used for training and
/// prediction alike, so both see the same function.
inline double tanh_fast(double x) {
  const double ax = x < 0 ? -x : x;
  if (ax < 1e-4) return x * (1.0 - x * x * (1.0 / 3.0 - x * x * (2.0 / 15.0)));
  const double t = std::exp(-2.0 * ax);
  const double y = (1.0 - t) / (1.0 + t);
  return x < 0 ? -y : y;
}

class Mlp {
 public:
  Mlp() = default;
  /// sizes = {inputs, hidden..., 1}; throws std::invalid_argument naming the bad size
  /// (< 1, > kMaxLayerWidth, fewer than two layers, or an output other than 1).
  explicit Mlp(std::vector<int> sizes);

  const std::vector<int>& sizes() const { return sizes_; }
  int inputs() const { return sizes_.front(); }
  int layers() const { return static_cast<int>(sizes_.size()) - 1; }  ///< weight layers
  Eigen::Index parameter_count() const { return parameter_count_; }

  Eigen::VectorXd weights;  ///< parameter_count() values

  /// Random initial weights: uniform in ±√(6/(in+out)) (Glorot), biases zero; the
  /// generator is seeded so a seed fixes the initialisation on every platform.
  void initialise(unsigned long long seed);

  /// Activations of a batch, kept for back-propagation: a[0] = X (inputs × N), a[l] the
  /// output of layer l; the last is the linear output (1 × N).
  struct Cache {
    std::vector<Eigen::MatrixXd> a;
    /// backward()'s dE/dz per layer, kept between calls at their sizes: one buffer resized
    /// from layer to layer was freed and allocated at every layer of every iteration, and
    /// glibc grew and trimmed its heap each time (a 4 220-pattern fit, train --distill
    /// 4000: 12 of its 50 s in the kernel).
    mutable std::vector<Eigen::MatrixXd> delta;
  };
  void forward(const Eigen::MatrixXd& X, Cache& cache) const;
  /// Gradient wrt the weights of Σ_n delta(n) · out_n, from a forward() cache.
  void backward(const Cache& cache, const Eigen::RowVectorXd& delta, Eigen::VectorXd& grad) const;
  /// Jacobian d out_n / d weights (N × parameter_count()), from a forward() cache.
  void jacobian(const Cache& cache, Eigen::MatrixXd& J) const;

  /// One pattern, no heap allocation: the output, and when dout_dx is not null the
  /// gradient wrt the inputs (inputs() values). Thread-safe (const, stack buffers).
  double evaluate(const double* x, double* dout_dx) const;

 private:
  std::vector<int> sizes_;
  std::vector<Eigen::Index> offsets_;  ///< start of W_l in weights; b_l follows W_l
  Eigen::Index parameter_count_ = 0;
};

}  // namespace flextune::surrogate
