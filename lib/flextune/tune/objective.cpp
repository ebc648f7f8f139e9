#include <flextune/sim/batch_oracle.hpp>
#include <flextune/tune/objective.hpp>
#include <flextune/tune/run_farm.hpp>
#include <flextune/util/joined.hpp>
#include <flextune/util/units.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>

namespace flextune::tune {
namespace {}  // namespace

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
                                 sim::SimulationOptions options,
                                 std::vector<ObjectiveTerm> objective,
                                 std::vector<sim::Metric> requirement_metrics)
    : Objective(std::move(names),
                [&] {
                  std::vector<std::string> r;
                  for (sim::Metric m : requirement_metrics) r.emplace_back(sim::metric_name(m));
                  return r;
                }()),
      model_(plant::build_arm([&] {
        plant::ArmParams p = arm;
        p.payload_mass_kg = task.payload_mass_kg;
        return p;
      }())),
      task_(task),
      law_(std::move(law)),
      options_(std::move(options)),
      objective_(std::move(objective)),
      requirement_metrics_(std::move(requirement_metrics)) {
  if (objective_.empty()) throw std::invalid_argument("the objective has no term");
  for (const auto& t : objective_) {
    if (!(std::isfinite(t.weight) && t.weight > 0)) {
      throw std::invalid_argument("objective weight of " + std::string(sim::metric_name(t.metric)) +
                                  " = " + std::to_string(t.weight) + ": must be finite and > 0");
    }
  }
  options_.theta_ref_rad = task.theta_ref_rad;
  // Observe exactly what is asked for: the criterion alone is the cheapest run.
  options_.secondary_criteria = false;
  options_.time_domain_metrics = false;
  std::vector<sim::Metric> needed = requirement_metrics_;
  for (const auto& t : objective_) needed.push_back(t.metric);
  sim::enable_metrics(options_, needed);
  options_.validate(model_);
  control::Gains probe = task.gains;
  for (const auto& n : gain_names()) set_gain(probe, n, get_gain(probe, n));
  (void)control::make_law(law_, probe);  // rejects an unknown law now, not mid-search
}

control::Gains OracleObjective::gains_at(const double* gains) const {
  control::Gains g = task_.gains;
  for (std::size_t i = 0; i < dimension(); ++i) set_gain(g, gain_names()[i], gains[i]);
  return g;
}

std::vector<Evaluation> Objective::evaluate_all(
    const std::vector<std::vector<double>>& points) const {
  std::vector<Evaluation> out;
  out.reserve(points.size());
  for (const auto& x : points) out.push_back(evaluate(x.data()));
  return out;
}

Evaluation OracleObjective::evaluate(const double* gains) const {
  return evaluation_of(run(gains));
}

sim::SimulationResult OracleObjective::run(const double* gains) const {
  count();
  if (RunFarm* farm = run_farm(); farm != nullptr && options_.sample_interval_s == 0) {
    return farm->run({run_key(gains)}).front();
  }
  const auto law = control::make_law(law_, gains_at(gains));
  return sim::simulate(model_, *law, options_);
}

std::vector<Evaluation> OracleObjective::evaluate_all(
    const std::vector<std::vector<double>>& points) const {
  std::vector<Evaluation> out;
  out.reserve(points.size());
  for (const auto& r : run_all(points)) out.push_back(evaluation_of(r));
  return out;
}

archive::RunKey OracleObjective::run_key(const double* gains, bool all_metrics) const {
  archive::RunKey k;
  k.arm = model_.params;  // the task's payload is in it
  k.law = law_;
  k.gains = gains_at(gains);
  k.options = all_metrics ? all_metrics_options() : options_;
  return k;
}

std::vector<sim::SimulationResult> OracleObjective::run_all(
    const std::vector<std::vector<double>>& points) const {
  for (const auto& x : points) {
    if (x.size() != dimension()) {
      throw std::invalid_argument("evaluate_all: a point has " + std::to_string(x.size()) +
                                  " gains, the objective takes " + std::to_string(dimension()));
    }
  }
  std::vector<sim::SimulationResult> runs;
  if (RunFarm* farm = run_farm(); farm != nullptr && options_.sample_interval_s == 0) {
    std::vector<archive::RunKey> keys;
    keys.reserve(points.size());
    for (const auto& x : points) keys.push_back(run_key(x.data()));
    runs = farm->run(keys);
  } else {
    std::vector<std::unique_ptr<control::ControlLaw>> laws;
    std::vector<sim::SimulationTask> tasks;
    for (const auto& x : points) {
      laws.push_back(control::make_law(law_, gains_at(x.data())));
      tasks.push_back({&model_, laws.back().get(), options_});
    }
    runs = sim::simulate_batch(tasks, sim::BatchOptions{0});
  }
  for (std::size_t i = 0; i < runs.size(); ++i) count();
  return runs;
}

Evaluation OracleObjective::evaluation_of(const sim::SimulationResult& r) const {
  Evaluation e;
  if (!r.stable) {
    e.reason = r.reason;
  } else if (!r.settled) {
    std::ostringstream out;
    out.precision(4);
    out << "not settled: |theta - theta_ref| = " << util::rad_to_deg(r.criteria.final_error_rad)
        << " deg at t_final, outside the " << 100 * options_.settling_band_fraction << " % band";
    e.reason = out.str();
  }
  e.feasible = r.settled;
  e.unsettled = r.stable && !r.settled;
  if (r.stable) {
    e.objective = 0;
    for (const auto& t : objective_)
      e.objective += t.weight * sim::metric_value(r.criteria, t.metric);
  } else {
    e.objective = std::numeric_limits<double>::infinity();
  }
  // A settled run whose J overflows (or is NaN) cannot be ranked: not an answer.
  if (e.feasible && !std::isfinite(e.objective)) {
    e.feasible = false;
    e.reason = "the objective is not finite at this settled run (its weights overflow)";
  }
  e.requirement_values.reserve(requirement_metrics_.size());
  for (sim::Metric m : requirement_metrics_) {
    e.requirement_values.push_back(sim::metric_value(r.criteria, m));
  }
  // The settling requirement's continuous excess, when the run measured it (it did for the
  // bound in options_.settling_bound_s, which TuneRequest sets from that requirement).
  if (!std::isnan(r.criteria.settling_bound_excess)) {
    e.requirement_excess.assign(requirement_metrics_.size(),
                                std::numeric_limits<double>::quiet_NaN());
    for (std::size_t j = 0; j < requirement_metrics_.size(); ++j) {
      if (requirement_metrics_[j] == sim::Metric::settling_time_s) {
        e.requirement_excess[j] = r.criteria.settling_bound_excess;
      }
    }
  }
  return e;
}

sim::SimulationOptions OracleObjective::all_metrics_options() const {
  sim::SimulationOptions o = options_;
  sim::enable_metrics(o, sim::all_metrics());
  return o;
}

sim::SimulationResult OracleObjective::simulate_all_metrics(const double* gains) const {
  count();
  if (RunFarm* farm = run_farm(); farm != nullptr && options_.sample_interval_s == 0) {
    return farm->run({run_key(gains, true)}).front();
  }
  const auto law = control::make_law(law_, gains_at(gains));
  return sim::simulate(model_, *law, all_metrics_options());
}

namespace {

std::size_t input_index(const surrogate::Model& m, const std::string& name) {
  for (std::size_t i = 0; i < m.input_count(); ++i) {
    if (m.input_names()[i] == name) return i;
  }
  throw std::invalid_argument("the surrogate has no input '" + name + "'");
}

std::size_t output_index(const surrogate::Model& m, const std::string& name) {
  if (auto k = m.find_output(name)) return *k;
  const std::string have = util::joined(m.output_names());
  throw std::invalid_argument("the surrogate" +
                              (m.source().empty() ? std::string() : " " + m.source()) +
                              " has no output '" + name + "' (it predicts " + have +
                              "): train one with that output, or use the oracle strategy");
}

}  // namespace

SurrogateObjective::SurrogateObjective(const surrogate::Model& model, const Task& task,
                                       std::vector<std::string> names,
                                       std::vector<ObjectiveTerm> objective,
                                       std::vector<std::string> requirement_names,
                                       bool task_inputs_required)
    : Objective(std::move(names), std::move(requirement_names)), model_(model) {
  for (const auto& n : gain_names()) index_.push_back(input_index(model, n));
  for (const auto& t : objective) {
    objective_outputs_.emplace_back(output_index(model, std::string(sim::metric_name(t.metric))),
                                    t.weight);
  }
  if (objective_outputs_.empty()) throw std::invalid_argument("the objective has no term");
  for (const auto& r : this->requirement_names()) {
    requirement_outputs_.push_back(output_index(model, r));
  }
  // The task (and the fixed gains) must lie in the model's domain; the tuned gains are
  // bounded by the tuner. Inputs that are neither stay at the domain's centre.
  std::vector<double> x(model.input_count());
  for (std::size_t i = 0; i < model.input_count(); ++i) {
    x[i] = 0.5 * (model.input_lower()[i] + model.input_upper()[i]);
  }
  const std::pair<const char*, double> fixed[] = {
      {"theta_ref_deg", util::rad_to_deg(task.theta_ref_rad)},
      {"payload_kg", task.payload_mass_kg},
      {"kp", task.gains.kp_V_per_rad},
      {"kd", task.gains.kd_V_s_per_rad},
      {"kvc", task.gains.kvc_V_s_per_m2}};
  for (const auto& [name, value] : fixed) {
    bool tuned = false;
    for (const auto& n : gain_names()) tuned = tuned || n == name;
    if (tuned) continue;
    const auto& inputs = model.input_names();
    if (!task_inputs_required && std::find(inputs.begin(), inputs.end(), name) == inputs.end())
      continue;
    x[input_index(model, name)] = value;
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
    const auto i = index_[g];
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
  std::copy(fixed_inputs_.begin(), fixed_inputs_.end(), x);
  for (std::size_t i = 0; i < dimension(); ++i) x[index_[i]] = gains[i];
}

double SurrogateObjective::stable_probability(const double* gains) const {
  double x[surrogate::kMaxLayerWidth];  // a model has at most this many inputs
  inputs(gains, x);
  return model_.stable_probability(x);
}

Evaluation SurrogateObjective::evaluate(const double* gains) const {
  return evaluate_with_gradient(gains, nullptr);
}

Evaluation SurrogateObjective::evaluate_with_gradient(const double* gains, double* grad) const {
  count();
  // No allocation per evaluation but the result's: a model has at most kMaxLayerWidth inputs.
  double x[surrogate::kMaxLayerWidth], dy[surrogate::kMaxLayerWidth];
  inputs(gains, x);
  Evaluation e;
  e.objective = 0;
  if (grad != nullptr) std::fill(grad, grad + dimension(), 0.0);
  for (const auto& [k, w] : objective_outputs_) {
    e.objective += w * model_.predict_output(k, x, grad != nullptr ? dy : nullptr);
    for (std::size_t i = 0; grad != nullptr && i < dimension(); ++i) grad[i] += w * dy[index_[i]];
  }
  e.requirement_values.reserve(requirement_outputs_.size());
  for (std::size_t k : requirement_outputs_) {
    e.requirement_values.push_back(model_.predict_output(k, x));
  }
  e.feasible = model_.stable_probability(x) >= 0.5;
  if (!e.feasible) e.reason = "predicted unstable";
  return e;
}

}  // namespace flextune::tune
