#include <flextune/surrogate/scg.hpp>

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace flextune::surrogate {

void ScgOptions::validate() const {
  std::ostringstream out;
  if (max_iterations < 1)
    out << "max_iterations = " << max_iterations << ": must be >= 1";
  else if (!(gradient_tolerance >= 0))
    out << "gradient_tolerance = " << gradient_tolerance << ": must be >= 0";
  else if (!(sigma > 0 && sigma <= 1e-2))
    out << "sigma = " << sigma << ": must be in (0, 1e-2]";
  else if (!(lambda_initial > 0))
    out << "lambda_initial = " << lambda_initial << ": must be > 0";
  else if (restart_interval < 0)
    out << "restart_interval = " << restart_interval << ": must be >= 0";
  else if (!(relative_function_tolerance >= 0))
    out << "relative_function_tolerance = " << relative_function_tolerance << ": must be >= 0";
  if (!out.str().empty()) throw std::invalid_argument("invalid SCG option " + out.str());
}

std::string to_string(ScgTermination t) {
  switch (t) {
    case ScgTermination::gradient_tolerance:
      return "gradient_tolerance";
    case ScgTermination::function_tolerance:
      return "function_tolerance";
    case ScgTermination::max_iterations:
      return "max_iterations";
    case ScgTermination::stopped_by_callback:
      return "stopped_by_callback";
    case ScgTermination::not_finite:
      return "not_finite";
  }
  return "?";
}

ScgSummary scg_minimize(const ValueAndGradient& f, Eigen::VectorXd& w, const ScgOptions& o,
                        const ScgCallback& callback) {
  o.validate();
  ScgSummary summary;
  const Eigen::Index n = w.size();
  const int restart = o.restart_interval > 0 ? o.restart_interval : static_cast<int>(n);
  Eigen::VectorXd g(n), g_sigma(n), g_new(n), w_trial(n);
  double E = f(w, g);
  ++summary.gradient_evaluations;
  summary.initial_value = E;
  if (!std::isfinite(E) || !g.allFinite()) {
    summary.termination = ScgTermination::not_finite;
    summary.final_value = E;
    return summary;
  }
  Eigen::VectorXd r = -g;  // r_k = −E'(w_k)
  Eigen::VectorXd p = r;
  double lambda = o.lambda_initial, lambda_bar = 0;
  bool success = true;
  double delta = 0;
  int successes = 0;
  double E_window = E;
  Eigen::VectorXd s(n);
  summary.termination = ScgTermination::max_iterations;
  for (int k = 1; k <= o.max_iterations; ++k) {
    summary.iterations = k;
    if (r.norm() <= o.gradient_tolerance) {
      summary.termination = ScgTermination::gradient_tolerance;
      break;
    }
    const double p2 = p.squaredNorm();
    const double p_norm = std::sqrt(p2);
    // Step 2: second-order information along p.
    if (success) {
      const double sigma_k = o.sigma / p_norm;
      w_trial = w + sigma_k * p;
      (void)f(w_trial, g_sigma);
      ++summary.gradient_evaluations;
      s = (g_sigma - g) / sigma_k;
      delta = p.dot(s);
    }
    // Step 3: scale (the λ-regularised curvature of eq. 23).
    delta += (lambda - lambda_bar) * p2;
    // Step 4: make the curvature positive.
    if (delta <= 0) {
      lambda_bar = 2.0 * (lambda - delta / p2);
      delta = -delta + lambda * p2;
      lambda = lambda_bar;
    }
    // Step 5: step size.
    const double mu = p.dot(r);
    const double alpha = mu / delta;
    // Step 6: comparison parameter.
    w_trial = w + alpha * p;
    const double E_trial = f(w_trial, g_new);
    ++summary.gradient_evaluations;
    // Near a minimum E − E_trial falls below the rounding error of E itself and Δ
    // becomes noise, which would stall the method at |E'| ~ √ε. There the decrease is
    // taken from the trapezoidal rule on the gradients, −½ α (E'(w) + E'(w + αp))ᵀp,
    // exact for a quadratic and free of cancellation.
    double decrease = E - E_trial;
    if (std::isfinite(E_trial) && std::fabs(decrease) <= 1e-10 * std::fabs(E)) {
      decrease = -0.5 * alpha * (g + g_new).dot(p);
    }
    const double Delta =
        std::isfinite(E_trial) && g_new.allFinite() ? 2.0 * delta * decrease / (mu * mu) : -1.0;
    // Step 7: accept or reject.
    if (Delta >= 0) {
      w = w_trial;
      E = E_trial;
      const Eigen::VectorXd r_new = -g_new;
      g = g_new;
      lambda_bar = 0;
      success = true;
      ++successes;
      if (successes % restart == 0) {
        p = r_new;
      } else {
        const double beta = (r_new.squaredNorm() - r_new.dot(r)) / mu;
        p = r_new + beta * p;
      }
      r = r_new;
      if (Delta >= 0.75) lambda = 0.25 * lambda;
      if (callback && !callback(k, w, E)) {
        summary.termination = ScgTermination::stopped_by_callback;
        break;
      }
      if (o.relative_function_tolerance > 0 && successes % 50 == 0) {
        if (E_window - E <= o.relative_function_tolerance * std::fabs(E_window)) {
          summary.termination = ScgTermination::function_tolerance;
          break;
        }
        E_window = E;
      }
    } else {
      lambda_bar = lambda;
      success = false;
    }
    // Step 8: increase the scale when the quadratic model was poor.
    if (Delta < 0.25) {
      lambda = lambda + delta * (1.0 - Delta) / p2;
      // A non-finite trial (Delta = −1 sentinel) must still shrink the step.
      if (!std::isfinite(lambda)) lambda = 1e300;
    }
    if (lambda > 1e300) lambda = 1e300;
  }
  summary.final_value = E;
  summary.final_gradient_norm = g.norm();
  if (summary.termination == ScgTermination::max_iterations && g.norm() <= o.gradient_tolerance) {
    summary.termination = ScgTermination::gradient_tolerance;
  }
  return summary;
}

}  // namespace flextune::surrogate
