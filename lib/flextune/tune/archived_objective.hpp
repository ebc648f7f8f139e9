// The oracle through the evaluation archive (archive/archive.hpp, docs/archive.md): a run
// the archive holds is not simulated again, a run it lacks is simulated and stored. The
// strategies see an Objective like any other, so none needs to know about the archive.
//
// Counting: evaluations() is what the strategy asked for (TuneSummary::oracle_evaluations
// keeps that meaning), oracle_runs() what was actually simulated, archive_hits() what the
// archive answered; evaluations() = oracle_runs() + archive_hits().
//
// An archived run gives the Evaluation the run gives, bit for bit (the result is stored by
// bit pattern and turned into an Evaluation by the same OracleObjective::evaluation_of),
// so a tuning that reads every run from the archive takes the same path to the same answer.
// Thread-safe as the oracle is; two threads asking for one new point at the same moment
// may both run it (both results are equal; the archive keeps one).
#pragma once

#include <flextune/archive/archive.hpp>
#include <flextune/tune/objective.hpp>

#include <atomic>

namespace flextune::tune {

/// The oracle's evaluation at the gains through the archive: read when held (*hit set),
/// else run and stored. What ArchivedObjective::evaluate does, for a caller that counts
/// hits its own way (robust tuning's per-sample oracles).
Evaluation evaluate_through(const OracleObjective& oracle, archive::Archive& archive,
                            const double* gains, bool* hit);

class ArchivedObjective final : public Objective {
 public:
  /// Both must outlive this object.
  ArchivedObjective(const OracleObjective& oracle, archive::Archive& archive);
  Evaluation evaluate(const double* gains) const override;
  /// The points the archive lacks go to the batch oracle together (a point given twice
  /// runs once); the rest are read.
  std::vector<Evaluation> evaluate_all(
      const std::vector<std::vector<double>>& points) const override;
  /// OracleObjective::simulate_all_metrics through the archive.
  sim::SimulationResult simulate_all_metrics(const double* gains) const;

  long oracle_runs() const { return runs_.load(); }
  long archive_hits() const { return hits_.load(); }
  const OracleObjective& oracle() const { return oracle_; }

 private:
  sim::SimulationResult run_or_read(const double* gains, bool all_metrics) const;
  const OracleObjective& oracle_;
  archive::Archive& archive_;
  mutable std::atomic<long> runs_{0}, hits_{0};
};

}  // namespace flextune::tune
