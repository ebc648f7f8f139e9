// Distillation ("model compression", Buciluǎ, Caruana & Niculescu-Mizil 2006): a small
// network, such as the chapter's single 5-5-7-1, is fitted to what a larger model (the
// teacher: by default the committee of ten that train() makes) predicts at many inputs
// drawn over the domain, beside the real patterns. No simulator run is added: the teacher
// learnt from the same data set. What it buys is the teacher's accuracy in a network of
// 80 weights (the committee averages ten fits, which a single fit on 220 patterns cannot).
//
// The student's classifier is the teacher's (fitted on the real patterns); the student's
// regressor is fitted by train() on the real fitting patterns with their true targets plus
// the synthetic ones, each synthetic point stable where the teacher's classifier says so
// (target: the teacher's log C), else a censored target as an unstable run is.
#pragma once

#include <flextune/data/dataset.hpp>
#include <flextune/surrogate/train.hpp>

#include <cstddef>

namespace flextune::surrogate {

struct DistillOptions {
  /// Synthetic inputs: a Latin hypercube of this many points in the data set's domain
  /// (uniform in physical units, as the fresh sets it is scored on), labelled by the
  /// teacher; 1 .. 200 000. Chosen by measurement for a single 5-5-7-1 student on eight
  /// 220-pattern adaptive designs (seeds 21-28) scored on four validation sets (seeds
  /// 5001-5004; never used for reporting), mean NMSE of log C: 1000 0.0211, 4000 0.0128,
  /// 16 000 no better on the two designs run (0.0086, 0.0291 against 0.0085, 0.0129) at
  /// four times the cost; undistilled with 8 restarts 0.0355. On fresh designs and sets:
  /// 0.0103 (docs/surrogate.md, "A single network distilled from the committee").
  std::size_t patterns = 4000;
  /// The teacher's fit. Its seed, test_fraction, log_offsets, threads and progress are the
  /// student's (so the teacher never sees the student's test rows and both scale the
  /// inputs alike); its outputs are none. Default: train()'s defaults.
  TrainOptions teacher;
  /// Throws std::invalid_argument naming the field, its value and the rule.
  void validate() const;
};

/// Fits the teacher on `data`, then the student (options `student`: hidden sizes,
/// committee, restarts, ...) on the real non-test patterns and the teacher's synthetic
/// ones. The summary's fits are the student's on the real patterns (train: the non-test
/// ones; test: the held-out ones, the teacher's test rows); its model's info records the
/// teacher and the synthetic design under "distillation". Throws std::invalid_argument as
/// train() does, and for a student with metric outputs (distillation fits the criterion
/// alone).
TrainSummary distill(const data::Dataset& data, const TrainOptions& student,
                     const DistillOptions& options);

}  // namespace flextune::surrogate
