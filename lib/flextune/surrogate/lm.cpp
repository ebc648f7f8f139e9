#include <flextune/surrogate/lm.hpp>

#include <ceres/ceres.h>

#include <limits>
#include <vector>

namespace flextune::surrogate {

namespace {

// All residuals in one block over one parameter block (the whole weight vector): the
// Jacobian is dense anyway, and one block lets back-propagation fill it in one pass.
class NetworkResiduals final : public ceres::CostFunction {
 public:
  NetworkResiduals(const Mlp& net, const Eigen::MatrixXd& U, const Eigen::VectorXd& t,
                   const Eigen::ArrayXd& censored)
      : net_(net), U_(U), t_(t), censored_(censored) {
    set_num_residuals(static_cast<int>(U.cols()));
    mutable_parameter_block_sizes()->push_back(static_cast<int>(net.parameter_count()));
  }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    // A private copy per call: Ceres may evaluate from several threads.
    Mlp net = net_;
    net.weights = Eigen::Map<const Eigen::VectorXd>(parameters[0], net.parameter_count());
    Mlp::Cache cache;
    net.forward(U_, cache);
    const Eigen::RowVectorXd r = surrogate::residuals(cache.a.back(), t_, censored_);
    for (Eigen::Index n = 0; n < U_.cols(); ++n) residuals[n] = r[n];
    if (jacobians && jacobians[0]) {
      Eigen::MatrixXd J;
      net.jacobian(cache, J);
      // A satisfied bound contributes nothing, so neither does its derivative.
      for (Eigen::Index n = 0; n < U_.cols(); ++n) {
        if (censored_[n] != 0 && r[n] == 0) J.row(n).setZero();
      }
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
          jacobians[0], J.rows(), J.cols()) = J;
    }
    return Eigen::Map<const Eigen::VectorXd>(residuals, U_.cols()).allFinite();
  }

 private:
  const Mlp& net_;
  const Eigen::MatrixXd& U_;
  const Eigen::VectorXd& t_;
  const Eigen::ArrayXd& censored_;
};

class EarlyStopping final : public ceres::IterationCallback {
 public:
  EarlyStopping(const Mlp& net, const double* parameters, const Eigen::MatrixXd& Uv,
                const Eigen::VectorXd& tv, const Eigen::ArrayXd& cv, int patience)
      : net_(net), parameters_(parameters), Uv_(Uv), tv_(tv), cv_(cv), patience_(patience) {}

  ceres::CallbackReturnType operator()(const ceres::IterationSummary& summary) override {
    if (!summary.step_is_successful && summary.iteration > 0) return ceres::SOLVER_CONTINUE;
    Mlp net = net_;
    net.weights = Eigen::Map<const Eigen::VectorXd>(parameters_, net.parameter_count());
    const double e = half_squared_residuals(net, Uv_, tv_, cv_);
    if (e < best_) {
      best_ = e;
      best_weights_ = net.weights;
      since_best_ = 0;
    } else if (++since_best_ >= patience_) {
      stopped_ = true;
      return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
    }
    return ceres::SOLVER_CONTINUE;
  }

  const Eigen::VectorXd& best_weights() const { return best_weights_; }
  bool stopped() const { return stopped_; }

 private:
  const Mlp& net_;
  const double* parameters_;
  const Eigen::MatrixXd& Uv_;
  const Eigen::VectorXd& tv_;
  const Eigen::ArrayXd& cv_;
  int patience_;
  double best_ = std::numeric_limits<double>::infinity();
  int since_best_ = 0;
  bool stopped_ = false;
  Eigen::VectorXd best_weights_;
};

}  // namespace

Eigen::RowVectorXd residuals(const Eigen::RowVectorXd& out, const Eigen::VectorXd& t,
                             const Eigen::ArrayXd& censored) {
  Eigen::RowVectorXd r = out - t.transpose();
  for (Eigen::Index n = 0; n < r.size(); ++n) {
    if (censored[n] != 0 && r[n] > 0) r[n] = 0;
  }
  return r;
}

double half_squared_residuals(const Mlp& net, const Eigen::MatrixXd& U, const Eigen::VectorXd& t,
                              const Eigen::ArrayXd& censored) {
  if (U.cols() == 0) return 0.0;
  Mlp::Cache cache;
  net.forward(U, cache);
  return 0.5 * residuals(cache.a.back(), t, censored).squaredNorm();
}

LmSummary lm_fit(Mlp& net, const Eigen::MatrixXd& U, const Eigen::VectorXd& t,
                 const Eigen::ArrayXd& censored, const Eigen::MatrixXd& Uv,
                 const Eigen::VectorXd& tv, const Eigen::ArrayXd& censored_v, const LmOptions& o) {
  std::vector<double> w(net.weights.data(), net.weights.data() + net.weights.size());
  ceres::Problem::Options problem_options;
  problem_options.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  problem.AddResidualBlock(new NetworkResiduals(net, U, t, censored), nullptr, w.data());

  ceres::Solver::Options options;
  options.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = o.max_iterations;
  options.function_tolerance = o.function_tolerance;
  options.gradient_tolerance = o.gradient_tolerance;
  options.parameter_tolerance = 1e-14;
  options.num_threads = 1;  // restarts run in parallel instead
  options.logging_type = ceres::SILENT;
  options.minimizer_progress_to_stdout = false;
  const bool early = Uv.cols() > 0;
  std::unique_ptr<EarlyStopping> stopper;
  if (early) {
    stopper = std::make_unique<EarlyStopping>(net, w.data(), Uv, tv, censored_v, o.patience);
    options.callbacks.push_back(stopper.get());
    options.update_state_every_iteration = true;
  }
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);

  LmSummary out;
  out.iterations = static_cast<int>(summary.iterations.size());
  out.termination = stopper && stopper->stopped() ? "validation early stop" : summary.message;
  if (early && stopper->best_weights().size() == net.parameter_count()) {
    net.weights = stopper->best_weights();
  } else {
    net.weights = Eigen::Map<const Eigen::VectorXd>(w.data(), net.parameter_count());
  }
  out.final_cost = half_squared_residuals(net, U, t, censored);
  return out;
}

}  // namespace flextune::surrogate
