#include <flextune/tune/objective.hpp>

#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace flextune::tune {
namespace {
constexpr double kDeg = 180.0 / 3.14159265358979323846;
}  // namespace

void set_gain(control::Gains& g, const std::string& name, double value) {
  if (name == "kp") {
    g.kp_V_per_rad = value;
  } else if (name == "kd") {
    g.kd_V_s_per_rad = value;
  } else if (name == "kvc") {
    g.kvc_V_s_per_m2 = value;
  } else {
    throw std::invalid_argument("unknown gain '" + name + "' (expected kp, kd or kvc)");
  }
}

double get_gain(const control::Gains& g, const std::string& name) {
  if (name == "kp") return g.kp_V_per_rad;
  if (name == "kd") return g.kd_V_s_per_rad;
  if (name == "kvc") return g.kvc_V_s_per_m2;
  throw std::invalid_argument("unknown gain '" + name + "' (expected kp, kd or kvc)");
}

Evaluation Objective::evaluate_with_gradient(const double*, double*) const {
  throw std::logic_error("this objective has no gradient");
}

OracleObjective::OracleObjective(const plant::ArmParams& arm, const Task& task,
                                 std::vector<std::string> names, std::string law,
                                 sim::SimulationOptions options)
    : Objective(std::move(names)),
      model_(plant::build_arm([&] {
        plant::ArmParams p = arm;
        p.payload_mass_kg = task.payload_mass_kg;
        return p;
      }())),
      task_(task),
      law_(std::move(law)),
      options_(std::move(options)) {
  options_.theta_ref_rad = task.theta_ref_rad;
  options_.secondary_criteria = false;
  options_.validate(model_);
  control::Gains probe = task.gains;
  for (const auto& n : gain_names()) set_gain(probe, n, get_gain(probe, n));
  (void)control::make_law(law_, probe);  // rejects an unknown law now, not mid-search
}

Evaluation OracleObjective::evaluate(const double* gains) const {
  count();
  control::Gains g = task_.gains;
  for (std::size_t i = 0; i < dimension(); ++i) set_gain(g, gain_names()[i], gains[i]);
  const auto law = control::make_law(law_, g);
  const sim::SimulationResult r = sim::simulate(model_, *law, options_);
  std::string reason;
  if (!r.stable) {
    reason = r.reason;
  } else if (!r.settled) {
    std::ostringstream out;
    out.precision(4);
    out << "not settled: |theta - theta_ref| = " << r.criteria.final_error_rad * kDeg
        << " deg at t_final, outside the " << 100 * options_.settling_band_fraction << " % band";
    reason = out.str();
  }
  return {r.criteria.criterion, r.settled, reason, r.stable && !r.settled};
}

namespace {

int input_index(const surrogate::Model& m, const std::string& name) {
  for (std::size_t i = 0; i < m.input_count(); ++i) {
    if (m.input_names()[i] == name) return static_cast<int>(i);
  }
  throw std::invalid_argument("the surrogate has no input '" + name + "'");
}

}  // namespace

SurrogateObjective::SurrogateObjective(const surrogate::Model& model, const Task& task,
                                       std::vector<std::string> names)
    : Objective(std::move(names)), model_(model), task_(task) {
  for (const auto& n : gain_names()) index_.push_back(input_index(model, n));
  // The task (and the fixed gains) must lie in the model's domain; the tuned gains are
  // bounded by the tuner.
  std::vector<double> x(model.input_count());
  for (std::size_t i = 0; i < model.input_count(); ++i) {
    x[i] = 0.5 * (model.input_lower()[i] + model.input_upper()[i]);
  }
  const std::vector<std::string> fixed = {"theta_ref_deg", "payload_kg", "kp", "kd", "kvc"};
  const double values[] = {task.theta_ref_rad * kDeg, task.payload_mass_kg, task.gains.kp_V_per_rad,
                           task.gains.kd_V_s_per_rad, task.gains.kvc_V_s_per_m2};
  for (std::size_t k = 0; k < fixed.size(); ++k) {
    bool tuned = false;
    for (const auto& n : gain_names()) tuned = tuned || n == fixed[k];
    if (!tuned) x[input_index(model, fixed[k])] = values[k];
  }
  fixed_inputs_ = x;  // the tuned entries are overwritten per evaluation
  std::string why;
  if (!model.in_domain(x.data(), &why)) {
    throw std::invalid_argument("task outside the surrogate's domain: " + why);
  }
}

void SurrogateObjective::require_bounds_in_domain(const std::vector<double>& lower,
                                                  const std::vector<double>& upper) const {
  for (std::size_t g = 0; g < dimension(); ++g) {
    const auto i = static_cast<std::size_t>(index_[g]);
    const double lo = model_.input_lower()[i], hi = model_.input_upper()[i];
    if (lower[g] < lo || upper[g] > hi) {
      std::ostringstream out;
      out << "bounds for " << gain_names()[g] << " [" << lower[g] << ", " << upper[g]
          << "] reach outside the surrogate's domain [" << lo << ", " << hi
          << "]: narrow them, train a model on a wider domain, or use the oracle strategy";
      throw std::invalid_argument(out.str());
    }
  }
}

void SurrogateObjective::inputs(const double* gains, double* x) const {
  for (std::size_t k = 0; k < fixed_inputs_.size(); ++k) x[k] = fixed_inputs_[k];
  for (std::size_t i = 0; i < dimension(); ++i) x[index_[i]] = gains[i];
}

double SurrogateObjective::stable_probability(const double* gains) const {
  double x[8];
  inputs(gains, x);
  return model_.stable_probability(x);
}

Evaluation SurrogateObjective::evaluate(const double* gains) const {
  count();
  double x[8];
  inputs(gains, x);
  const bool feasible = model_.stable_probability(x) >= 0.5;
  return {model_.predict(x), feasible, feasible ? std::string() : "predicted unstable"};
}

Evaluation SurrogateObjective::evaluate_with_gradient(const double* gains, double* grad) const {
  count();
  double x[8], dx[8];
  inputs(gains, x);
  const double c = model_.predict_with_gradient(x, dx);
  for (std::size_t i = 0; i < dimension(); ++i) grad[i] = dx[index_[i]];
  const bool feasible = model_.stable_probability(x) >= 0.5;
  return {c, feasible, feasible ? std::string() : "predicted unstable"};
}

}  // namespace flextune::tune
