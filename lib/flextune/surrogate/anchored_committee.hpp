// A committee of small networks for a handful of exact observations: the learning loop's
// surrogate (tune/learn.hpp), refitted after every batch of oracle runs.
//
// Anchored ensembling (Pearce, Leibfried, Brintrup, "Uncertainty in neural networks:
// approximately Bayesian ensembling", AISTATS 2020): member k is fitted to the data with
// its weights pulled towards its own random draw w0_k from the prior (Glorot), not
// towards zero,
//   E_k(w) = ½ Σ_i r_i(w)² + ½ λ |w − w0_k|²,
// so the members agree where the data are and keep their prior's spread away from them:
// the committee's standard deviation is an uncertainty, which the chapter's committee (all
// members decayed to zero, fitted on hundreds of patterns) is not. Targets are
// standardised; an observation may be a lower bound only (a run that did not settle: its
// criterion is at least the worst settled one), penalised only below it, as the training
// of the global surrogate treats unstable patterns (surrogate/train.hpp).
//
// Every member's fit is seeded by (seed, member), and members are placed by index, so the
// committee is the same whatever the number of threads. A warm start begins each member
// from its last weights (same anchors): measured by benchmarks/learn_loop.
#pragma once

#include <flextune/surrogate/mlp.hpp>

#include <Eigen/Dense>

#include <vector>

namespace flextune::surrogate {

struct AnchoredCommitteeOptions {
  int members = 8;                ///< ≥ 2 (the spread needs two)
  std::vector<int> hidden = {8};  ///< tanh layers, each 1..kMaxLayerWidth
  /// λ of the anchor term, on standardised targets (> 0): the observations are exact, so
  /// the data term must dominate; 1e-3 left misfits of 0.07 in log C at the runs, which
  /// drew the loop's steps to spurious dips.
  double anchor_weight = 1e-5;
  /// The prior's scale: anchors (and first starts) are Glorot draws times this (> 0). A
  /// larger prior lets the members disagree more between the observations. Chosen with
  /// anchor_weight on one gain (benchmarks/learn_loop, 24 tasks each of seeds 11, 13, 14;
  /// within 1 % of the dense optimum / runs spent, mean): prior 1 with λ 1e-3: 14/24;
  /// prior 2: 24, 23, 24 of 24, 9.7 runs (seed 11); 3: 23/24, 9.8; 1.5: 22/24; 8: 23/24,
  /// 12.2 runs. Reported on fresh seeds in docs/tuning.md.
  double prior_scale = 2.0;
  int max_iterations = 2000;  ///< SCG iterations per member fit (≥ 1)
  unsigned long long seed = 1;
  unsigned threads = 0;  ///< 0: every core
  /// Throws std::invalid_argument naming the field, its value and the rule.
  void validate() const;
};

class AnchoredCommittee {
 public:
  /// X: inputs × observations, each input scaled to [−1, 1]; y: the targets; lower_bound:
  /// per observation, y is only a lower bound. Needs at least one exact target. With
  /// warm_start and a committee of the same shape fitted before, members start from their
  /// last weights.
  void fit(const Eigen::MatrixXd& X, const Eigen::VectorXd& y, const std::vector<bool>& lower_bound,
           const AnchoredCommitteeOptions& options, bool warm_start);
  bool fitted() const { return !members_.empty(); }

  struct Prediction {
    double mean = 0;  ///< of the members, in the targets' unit
    double std = 0;   ///< sample standard deviation of the members
  };
  /// At x (inputs() values in [−1, 1]). Thread-safe.
  Prediction predict(const double* x) const;
  int inputs() const { return members_.empty() ? 0 : members_.front().inputs(); }

 private:
  std::vector<Mlp> members_;
  std::vector<Eigen::VectorXd> anchors_;
  double mean_ = 0, scale_ = 1;
};

}  // namespace flextune::surrogate
