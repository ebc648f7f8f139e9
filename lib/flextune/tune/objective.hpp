// The criterion as an objective of the tuned gains for a fixed task (DESIGN §6). Two
// implementations: the oracle (the simulator, exact and costly) and the surrogate (the
// network, with its exact gradient). A user adds their own by deriving from Objective.
#pragma once

#include <flextune/archive/run_key.hpp>
#include <flextune/control/law.hpp>
#include <flextune/plant/arm.hpp>
#include <flextune/sim/metric.hpp>
#include <flextune/sim/simulator.hpp>
#include <flextune/surrogate/model.hpp>
#include <flextune/util/units.hpp>

#include <atomic>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace flextune::tune {

/// The step task and the gains that stay fixed. θref in radians (SI inside).
struct Task {
  double theta_ref_rad = util::deg_to_rad(24.0);  // as an option or file of 24 deg reads
  double payload_mass_kg = 0.5;
  control::Gains gains;  ///< the fixed gains; the tuned ones are overwritten per evaluation
};

/// Names of tunable gains: "kp", "kd", "kvc".
void set_gain(control::Gains& gains, const std::string& name, double value);
double get_gain(const control::Gains& gains, const std::string& name);

/// One evaluation of an objective at some gains.
struct Evaluation {
  /// J (by default the criterion C); +∞ when the run diverged. J ≥ 0: every strategy takes
  /// a negative or non-finite J for a failed point (the searches work on log J).
  double objective = 0;
  /// The objective's requirement metrics, in requirement_names() order (the oracle's
  /// values, or the surrogate's predictions); NaN where the run did not reach them.
  std::vector<double> requirement_values;
  /// The oracle: the run is settled (DESIGN §9: stable, and inside the 2 % band at ts); the
  /// surrogate: its classifier says stable. A tuner accepts only feasible points, and of
  /// those only the ones whose requirement values are within their bounds.
  bool feasible = false;
  std::string reason;  ///< why infeasible
  /// The oracle: infeasible only because the stable run did not settle.
  bool unsettled = false;
  /// Per requirement (requirement_names() order), or empty: the objective's own measure of
  /// how far the run is from meeting the bound it was made for, ≤ 0 exactly when the value
  /// meets that bound and continuous where the value jumps; NaN where it has none. The learn
  /// strategy models it in place of the relative excess (v − b)/|b| and still accepts by the
  /// values (minimize()'s methods read the relative excess: the own one measured no better
  /// there, docs/tuning.md). The oracle supplies it for a settling-time
  /// requirement whose bound it was given (SimulationOptions::settling_bound_s):
  /// sim::Criteria::settling_bound_excess, continuous where the settling time jumps by half a
  /// period.
  std::vector<double> requirement_excess{};
  bool stable() const { return feasible || unsettled; }
};

/// J at or below this is zero to every strategy (their log J is capped here): an accepted
/// run there cannot be improved, so the searches stop at it (minimize()'s NLopt methods and
/// Brent's, the learn loop; a grid completes its sweep).
inline constexpr double kSmallestObjective = 1e-300;
/// Whether J keeps the contract (finite, ≥ 0): every other J is a failed point.
inline bool is_valid_objective(double j) {
  return std::isfinite(j) && j >= 0;
}

/// What tune() minimises: J(gains), and the metrics that requirements bound. A user's own
/// objective derives from this and runs through every oracle strategy (and the surrogate
/// ones with a model trained for it), the same verification and the same report.
class Objective {
 public:
  /// gain_names: what evaluate() takes, in order; requirement_names: the metrics its
  /// Evaluation::requirement_values hold, in order (any names; the built-in oracle's are
  /// DESIGN §9 metric names).
  explicit Objective(std::vector<std::string> gain_names,
                     std::vector<std::string> requirement_names = {})
      : names_(std::move(gain_names)), requirement_names_(std::move(requirement_names)) {}
  virtual ~Objective() = default;
  const std::vector<std::string>& gain_names() const { return names_; }
  const std::vector<std::string>& requirement_names() const { return requirement_names_; }
  std::size_t dimension() const { return names_.size(); }
  /// J at the given gains (gain_names() order). Thread-safe for concurrent calls.
  virtual Evaluation evaluate(const double* gains) const = 0;
  /// Whether evaluate_with_gradient gives dJ/dgain.
  virtual bool has_gradient() const { return false; }
  virtual Evaluation evaluate_with_gradient(const double* gains, double* dJ_dgain) const;
  /// J at each of several points (each in gain_names() order), as evaluate() gives it at
  /// each; the default calls evaluate() in turn. The oracle runs them together (the batch
  /// oracle, on every core).
  virtual std::vector<Evaluation> evaluate_all(
      const std::vector<std::vector<double>>& points) const;
  long evaluations() const { return evaluations_.load(); }

 protected:
  void count() const { ++evaluations_; }

 private:
  std::vector<std::string> names_, requirement_names_;
  mutable std::atomic<long> evaluations_{0};
};

/// A term of a weighted-sum objective: weight · metric, weight > 0.
struct ObjectiveTerm {
  sim::Metric metric = sim::Metric::criterion;
  double weight = 1.0;
};

/// The simulator: exact; feasible when the run is settled (DESIGN §9). A stable run that
/// never settles can have a small criterion (the joint creeps, so the arm barely vibrates)
/// and is infeasible with a reason. The run observes exactly what the objective terms and
/// requirement metrics need (sim::enable_metrics), so a criterion-only objective costs a
/// criterion-only run, and a requirement on overshoot is never silently NaN.
class OracleObjective final : public Objective {
 public:
  /// options: the simulator's (horizon, saturation, integrator); θref comes from the task.
  OracleObjective(const plant::ArmParams& arm, const Task& task, std::vector<std::string> names,
                  std::string law = "mpid", sim::SimulationOptions options = {},
                  std::vector<ObjectiveTerm> objective = {{sim::Metric::criterion, 1.0}},
                  std::vector<sim::Metric> requirement_metrics = {});
  Evaluation evaluate(const double* gains) const override;
  /// The same runs as evaluate() at each point, bit for bit, through sim::simulate_batch.
  std::vector<Evaluation> evaluate_all(
      const std::vector<std::vector<double>>& points) const override;
  /// One run at the gains with every DESIGN §9 metric observed (for the report).
  sim::SimulationResult simulate_all_metrics(const double* gains) const;

  // The pieces evaluate() is made of, for a decorator that keeps the runs
  // (ArchivedObjective): each run counted as an evaluation, as evaluate() counts it.
  /// The simulator's run at the gains (evaluate() is evaluation_of(run(gains))).
  sim::SimulationResult run(const double* gains) const;
  /// The runs at several points, through the batch oracle, bit for bit run() at each.
  std::vector<sim::SimulationResult> run_all(const std::vector<std::vector<double>>& points) const;
  /// The Evaluation this objective makes of a run at its options.
  Evaluation evaluation_of(const sim::SimulationResult& r) const;
  /// Everything that determines run(gains) (or, with all_metrics, simulate_all_metrics).
  archive::RunKey run_key(const double* gains, bool all_metrics = false) const;

 private:
  control::Gains gains_at(const double* gains) const;
  sim::SimulationOptions all_metrics_options() const;
  plant::ArmModel model_;
  Task task_;
  std::string law_;
  sim::SimulationOptions options_;
  std::vector<ObjectiveTerm> objective_;
  std::vector<sim::Metric> requirement_metrics_;
};

/// The network: cheap; feasible when its classifier says stable. J = Σ weight · the
/// model's output of that metric, each requirement value the output of its metric, every
/// input found by name (the model's input_names()) with sizes from the model. A model of
/// the arm has the task's inputs (theta_ref_deg, payload_kg and the fixed gains); with
/// `task_inputs_required` false (a network of a user's own simulator, tune()'s custom
/// oracle) those the model lacks are skipped. Throws std::invalid_argument when the task
/// lies outside the model's domain, or the model has no output for a metric asked for.
class SurrogateObjective final : public Objective {
 public:
  SurrogateObjective(const surrogate::Model& model, const Task& task,
                     std::vector<std::string> names,
                     std::vector<ObjectiveTerm> objective = {{sim::Metric::criterion, 1.0}},
                     std::vector<std::string> requirement_names = {},
                     bool task_inputs_required = true);
  Evaluation evaluate(const double* gains) const override;
  bool has_gradient() const override { return true; }
  Evaluation evaluate_with_gradient(const double* gains, double* dJ_dgain) const override;
  double stable_probability(const double* gains) const;
  /// The network is only trusted where it was trained: throws std::invalid_argument when
  /// the bounds of a tuned gain reach outside the model's domain.
  void require_bounds_in_domain(const std::vector<double>& lower,
                                const std::vector<double>& upper) const;

 private:
  void inputs(const double* gains, double* x) const;
  const surrogate::Model& model_;
  std::vector<std::size_t> index_;    ///< model input index of each tuned gain
  std::vector<double> fixed_inputs_;  ///< the model's inputs for this task
  std::vector<std::pair<std::size_t, double>> objective_outputs_;  ///< (output, weight)
  std::vector<std::size_t> requirement_outputs_;
};

}  // namespace flextune::tune
