// Back-propagation against central finite differences: the gradient wrt the weights
// (SSE and batch Jacobian), wrt the inputs (single pattern), and the model's dC/dx in
// physical units through the input scalers (log and linear) and a committee.
#include <flextune/surrogate/mlp.hpp>
#include <flextune/surrogate/model.hpp>

#include "check.hpp"

#include <cmath>
#include <cstdio>

using namespace flextune::surrogate;

namespace {

double rel_err(double a, double b) {
  return std::fabs(a - b) / std::max(1e-8, std::fabs(b));
}

double sse(Mlp& net, const Eigen::MatrixXd& X, const Eigen::VectorXd& t) {
  Mlp::Cache c;
  net.forward(X, c);
  return 0.5 * (c.a.back().transpose() - t).squaredNorm();
}

}  // namespace

int main() {
  const unsigned long long seed = 20261212;
  std::printf("seed %llu\n", seed);
  for (const std::vector<int>& sizes :
       {std::vector<int>{5, 5, 7, 1}, std::vector<int>{2, 10, 10, 1}, std::vector<int>{3, 4, 1}}) {
    Mlp net(sizes);
    net.initialise(seed);
    // Non-zero biases, so their gradients are exercised too.
    for (Eigen::Index k = 0; k < net.parameter_count(); ++k) {
      net.weights[k] += 0.1 * std::sin(1.7 * static_cast<double>(k));
    }
    const int n = 9;
    Eigen::MatrixXd X(sizes[0], n);
    for (int i = 0; i < X.size(); ++i) X.data()[i] = std::cos(0.37 * i + 0.2);
    Eigen::VectorXd t(n);
    for (int i = 0; i < n; ++i) t[i] = 0.3 * std::sin(1.1 * i);

    // dE/dw of E = ½ Σ (out − t)².
    Mlp::Cache cache;
    net.forward(X, cache);
    const Eigen::RowVectorXd residual = cache.a.back() - t.transpose();
    Eigen::VectorXd grad;
    net.backward(cache, residual, grad);
    Eigen::MatrixXd J;
    net.jacobian(cache, J);
    const double h = 1e-6;
    double worst = 0, worst_j = 0;
    for (Eigen::Index k = 0; k < net.parameter_count(); ++k) {
      const double w0 = net.weights[k];
      net.weights[k] = w0 + h;
      const double ep = sse(net, X, t);
      Mlp::Cache cp;
      net.forward(X, cp);
      net.weights[k] = w0 - h;
      const double em = sse(net, X, t);
      Mlp::Cache cm;
      net.forward(X, cm);
      net.weights[k] = w0;
      const double fd = (ep - em) / (2 * h);
      worst = std::max(worst, rel_err(grad[k], fd));
      const Eigen::RowVectorXd col = (cp.a.back() - cm.a.back()) / (2 * h);
      for (int p = 0; p < n; ++p) worst_j = std::max(worst_j, rel_err(J(p, k), col[p]));
    }
    CHECK(worst <= 1e-6);
    CHECK(worst_j <= 1e-6);
    std::printf("layers %zu: worst relative error, weights %.2e, Jacobian %.2e\n", sizes.size(),
                worst, worst_j);
    // The batched Jacobian contracted with the residual is the gradient.
    CHECK((J.transpose() * residual.transpose() - grad).norm() <= 1e-12 * (1 + grad.norm()));

    // Single-pattern evaluation: same output as the batch, and d out / d x.
    std::vector<double> dx(static_cast<std::size_t>(sizes[0]));
    for (int p = 0; p < n; ++p) {
      const double out = net.evaluate(X.col(p).data(), dx.data());
      CHECK_NEAR(out, cache.a.back()(0, p), 1e-14, 1e-14);
      for (int i = 0; i < sizes[0]; ++i) {
        Eigen::VectorXd xp = X.col(p), xm = X.col(p);
        xp[i] += h;
        xm[i] -= h;
        const double fd =
            (net.evaluate(xp.data(), nullptr) - net.evaluate(xm.data(), nullptr)) / (2 * h);
        CHECK(rel_err(dx[i], fd) <= 1e-6);
      }
    }
  }

  // The model's gradient in physical units, through log and linear scalers, for one
  // network and a committee of two.
  for (int members : {1, 2}) {
    std::vector<InputScaling> in = {{"theta_ref_deg", 5, 25, true, 0.0},
                                    {"payload_kg", 0.25, 0.5, false, 0.0},
                                    {"kp", 300, 800, false, 0.0},
                                    {"kd", 100, 400, false, 0.0},
                                    {"kvc", 0, 1e6, true, 2e4}};
    std::vector<Mlp> nets;
    for (int m = 0; m < members; ++m) {
      Mlp net({5, 5, 7, 1});
      net.initialise(seed + static_cast<unsigned long long>(m));
      nets.push_back(net);
    }
    const Model model(in, TargetScaling{-8.0, 2.0, -1e300, 1e300}, nets, Mlp(), 1.0,
                      nlohmann::json::object());
    const double x[5] = {17.0, 0.33, 640.0, 210.0, 3.5e5};
    double g[5];
    const double c = model.predict_with_gradient(x, g);
    CHECK(c == model.predict(x));
    for (int i = 0; i < 5; ++i) {
      double xp[5], xm[5];
      std::copy(x, x + 5, xp);
      std::copy(x, x + 5, xm);
      const double step = 1e-6 * std::max(1.0, std::fabs(x[i]));
      xp[i] += step;
      xm[i] -= step;
      const double fd = (model.predict(xp) - model.predict(xm)) / (2 * step);
      CHECK(rel_err(g[i], fd) <= 1e-6);
    }
  }
  return flextune_test::report();
}
