// The criterion as an objective of the tuned gains for a fixed task (DESIGN §6). Two
// implementations: the oracle (the simulator, exact and costly) and the surrogate (the
// network, with its exact gradient). A user adds their own by deriving from Objective.
#pragma once

#include <flextune/control/law.hpp>
#include <flextune/plant/arm.hpp>
#include <flextune/sim/simulator.hpp>
#include <flextune/surrogate/model.hpp>

#include <atomic>
#include <string>
#include <vector>

namespace flextune::tune {

/// The step task and the gains that stay fixed. θref in radians (SI inside).
struct Task {
  double theta_ref_rad = 24.0 * 3.14159265358979323846 / 180.0;
  double payload_mass_kg = 0.5;
  control::Gains gains;  ///< the fixed gains; the tuned ones are overwritten per evaluation
};

/// Names of tunable gains: "kp", "kd", "kvc".
void set_gain(control::Gains& gains, const std::string& name, double value);
double get_gain(const control::Gains& gains, const std::string& name);

struct Evaluation {
  double criterion = 0;  ///< C, +∞ when the run diverged
  /// The oracle: the run is settled (DESIGN §9: stable, and inside the 2 % band at ts); the
  /// surrogate: its classifier says stable. A tuner accepts only feasible points.
  bool feasible = false;
  std::string reason;  ///< why infeasible
  /// The oracle: infeasible only because the stable run did not settle.
  bool unsettled = false;
  bool stable() const { return feasible || unsettled; }
};

class Objective {
 public:
  explicit Objective(std::vector<std::string> gain_names) : names_(std::move(gain_names)) {}
  virtual ~Objective() = default;
  const std::vector<std::string>& gain_names() const { return names_; }
  std::size_t dimension() const { return names_.size(); }
  /// C at the given gains (names order). Thread-safe for concurrent calls.
  virtual Evaluation evaluate(const double* gains) const = 0;
  /// Whether evaluate_with_gradient gives dC/dgain.
  virtual bool has_gradient() const { return false; }
  virtual Evaluation evaluate_with_gradient(const double* gains, double* dC_dgain) const;
  long evaluations() const { return evaluations_.load(); }

 protected:
  void count() const { ++evaluations_; }

 private:
  std::vector<std::string> names_;
  mutable std::atomic<long> evaluations_{0};
};

/// The simulator: exact; feasible when the run is settled (DESIGN §9). A stable run that
/// never settles can have a small criterion (the joint creeps, so the arm barely vibrates)
/// and is infeasible with a reason. Settledness is read from the final state, so it costs
/// nothing over the criterion-only run.
class OracleObjective final : public Objective {
 public:
  OracleObjective(const plant::ArmParams& arm, const Task& task, std::vector<std::string> names,
                  std::string law = "mpid", sim::SimulationOptions options = {});
  Evaluation evaluate(const double* gains) const override;

 private:
  plant::ArmModel model_;
  Task task_;
  std::string law_;
  sim::SimulationOptions options_;
};

/// The network: cheap, with an exact gradient; feasible when its classifier says stable.
/// Throws std::invalid_argument when the task lies outside the model's domain.
class SurrogateObjective final : public Objective {
 public:
  SurrogateObjective(const surrogate::Model& model, const Task& task,
                     std::vector<std::string> names);
  Evaluation evaluate(const double* gains) const override;
  bool has_gradient() const override { return true; }
  Evaluation evaluate_with_gradient(const double* gains, double* dC_dgain) const override;
  double stable_probability(const double* gains) const;
  /// The network is only trusted where it was trained: throws std::invalid_argument when
  /// the bounds of a tuned gain reach outside the model's domain.
  void require_bounds_in_domain(const std::vector<double>& lower,
                                const std::vector<double>& upper) const;

 private:
  void inputs(const double* gains, double* x) const;
  const surrogate::Model& model_;
  Task task_;
  std::vector<int> index_;            ///< model input index of each tuned gain
  std::vector<double> fixed_inputs_;  ///< the model's inputs for this task
};

}  // namespace flextune::tune
