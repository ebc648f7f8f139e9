// A data set designed in stages around the stability cliff. A space-filling LHS spends its
// oracle runs evenly, but the surrogate's error sits almost all where C climbs steeply
// before the arm goes unstable (high Kvc, high Kp, low Kd), which 220 LHS patterns sample
// with four or five points. Here a first LHS share is run, a cheap screening model is
// trained on it, and each further stage runs the oracle where that model is least sure:
// predicted stability near 1/2, or predicted log C near the top of the stable range; a
// greedy maximin choice keeps the points apart.
//
// Measured on fresh data (220 patterns, default domain, eight designs, seeds 41-48, each
// scored on eight independent sets of 205 uniform-random patterns, seeds 7101-7108, drawn
// after the options were chosen; benchmarks/surrogate_accuracy, docs/surrogate.md): the
// default model's NMSE on log C, mean 0.0064, per set 0.0045-0.0091 (on LHS designs
// 0.040, 0.026-0.054); without the committee-disagreement term and with 2 restarts it was
// 0.0101.
//
// Deterministic for a seed (training is), so an interrupted run resumes: completed stages
// are replayed from the file, the selection of the next stage comes out the same.
#pragma once

#include <flextune/data/generate.hpp>
#include <flextune/surrogate/model.hpp>
#include <flextune/surrogate/train.hpp>

#include <vector>

namespace flextune::surrogate {

/// Each chosen point scores this many candidates at most: the candidate pool is held in
/// memory (5 doubles a candidate), so the cap bounds it.
inline constexpr std::size_t kMaxCandidatesPerPoint = 10000;

struct AdaptiveDesignOptions {
  /// Share of the patterns in the first, space-filling (LHS) stage, in (0, 1]. 0.55 with
  /// two further stages measured better than 0.68 with two or 0.45 with three.
  double initial_fraction = 0.55;
  int rounds = 2;  ///< further stages, ≥ 1; the remaining patterns split evenly
  /// Candidates scored per point to choose (a Sobol' set of this many times the stage's
  /// size, at least 2000); the screening model costs about 1 µs a candidate.
  std::size_t candidates_per_point = 100;  ///< 1..kMaxCandidatesPerPoint
  /// Weight (per e-fold, ≥ 0, finite) of the screening committee's disagreement in a
  /// candidate's score: the standard deviation of its members' log C. 0: not used (the
  /// score is stability uncertainty and closeness to the top of the stable range only).
  /// Default 3: the default model (restarts 2) on eight 220-pattern designs (seeds 21-28),
  /// scored on four validation sets (seeds 5001-5004, ~200 stable uniform-random patterns
  /// each, never used for reporting), mean NMSE of log C 0.0105 without, 0.0095 with 1,
  /// 0.0086 with 3, 0.0087 with 10 (worst design-set pair 0.018 and 0.022, 0.030, 0.017,
  /// 0.035); with 4 restarts 0.0089 without, 0.0078 with 3. The largest errors of the
  /// model without it sat at low and middle Kvc (1e4-1e5), away from the cliff the other
  /// two terms look for, where 220 patterns leave the committee's members free to differ.
  double disagreement_weight = 3.0;
  /// The screening model: a smaller committee, fewer restarts and iterations than the
  /// default model, which choose the same points at a third of the training time.
  TrainOptions screening = default_screening();

  static TrainOptions default_screening();
  /// Throws std::invalid_argument naming the field and value.
  void validate() const;
  nlohmann::json to_json() const;  ///< for the data set's provenance
};

/// Generates (or resumes) the staged data set. `options.design` is unused (the first stage
/// is an LHS), `options.n` is the total; the sidecar records design "adaptive" and the
/// adaptive options. Progress counts all stages.
data::Dataset generate_adaptive(const data::GenerateOptions& options,
                                const AdaptiveDesignOptions& adaptive,
                                const data::ProgressCallback& progress = {},
                                data::GenerateSummary* summary = nullptr);

/// The provenance (sidecar) of such a data set.
nlohmann::json adaptive_provenance(const data::GenerateOptions& options,
                                   const AdaptiveDesignOptions& adaptive);

/// Chooses `count` of the `candidates` (physical units) for the oracle: scored by the
/// model (uncertain stability, or log C within 4 of `top_log_c`, the largest stable
/// log C so far; plus disagreement_weight × the spread of its committee's log C), then greedily the
/// one farthest (in the unit box of `domain`) from `existing` and the points already chosen,
/// distance weighted by 0.5 + score. Returns indices into `candidates`.
std::vector<std::size_t> choose_points(const Model& screening,
                                       const std::vector<std::vector<double>>& candidates,
                                       const std::vector<std::vector<double>>& existing,
                                       const data::Domain& domain, double top_log_c,
                                       std::size_t count, double disagreement_weight = 0.0);

}  // namespace flextune::surrogate
