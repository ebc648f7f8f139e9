// Distillation (surrogate/distill.hpp): the student's classifier is the teacher's, the
// teacher is fitted with the student's seed, split and scaling, the held-out test rows
// reach neither fit, the student follows the teacher between the data far more closely
// than the same network fitted to the data alone, the report's fits are on the real
// patterns, and bad options are refused.
#include <flextune/surrogate/distill.hpp>
#include <flextune/surrogate/train.hpp>

#include "check.hpp"
#include "smooth_data.hpp"

#include <cmath>
#include <cstdio>
#include <vector>

using namespace flextune;
using namespace flextune::surrogate;

namespace {

TrainOptions student_options() {
  TrainOptions o;
  o.hidden = {3};
  o.committee = 1;
  o.restarts = 1;
  o.seed = 5;
  o.test_fraction = 0.2;
  o.validation_fraction = 0.2;
  o.max_iterations = 1500;
  o.patience = 200;
  o.log_offsets.clear();
  o.classifier_max_iterations = 500;
  o.threads = 2;
  return o;
}

DistillOptions distill_options() {
  DistillOptions o;
  o.patterns = 600;
  o.teacher.hidden = {8};
  o.teacher.committee = 4;
  o.teacher.restarts = 1;
  o.teacher.max_iterations = 1500;
  o.teacher.patience = 200;
  o.teacher.classifier_max_iterations = 500;
  // Overridden by the student's (the test below checks that they are):
  o.teacher.seed = 77;
  o.teacher.test_fraction = 0.5;
  return o;
}

// Mean squared difference of log C between two models over a grid of points both call
// stable.
double mean_squared_log_gap(const Model& a, const Model& b) {
  double sum = 0;
  int count = 0;
  for (int i = 0; i <= 20; ++i) {
    for (int j = 0; j <= 20; ++j) {
      const double x[2] = {-1.0 + 0.1 * i, 0.1 * j};
      if (a.stable_probability(x) < 0.5 || b.stable_probability(x) < 0.5) continue;
      const double gap = a.predict_log(x) - b.predict_log(x);
      sum += gap * gap;
      ++count;
    }
  }
  return count > 0 ? sum / count : NAN;
}

}  // namespace

int main() {
  // 40 patterns of the smooth problem with an unstable corner.
  const data::Dataset d = flextune_test::smooth_dataset(40, data::DesignKind::lhs, 5, true);
  const TrainOptions student = student_options();
  const DistillOptions options = distill_options();
  const TrainSummary distilled = distill(d, student, options);

  // The teacher as distill() must fit it: the student's seed, split, scaling and threads.
  TrainOptions teacher_options = options.teacher;
  teacher_options.seed = student.seed;
  teacher_options.test_fraction = student.test_fraction;
  teacher_options.log_offsets = student.log_offsets;
  const TrainSummary teacher = train(d, teacher_options);
  CHECK(distilled.test_rows == teacher.test_rows);
  CHECK(!distilled.test_rows.empty());
  CHECK(distilled.model.classifier().weights.size() > 0);
  CHECK(distilled.model.classifier().weights == teacher.model.classifier().weights);
  CHECK(distilled.model.regressors().size() == 1);
  CHECK(distilled.model.regressor().weights.size() == 3 * 2 + 3 + 3 + 1);

  // TrainOptions::fit_classifier false (how distill() fits its student): no classifier.
  TrainOptions without_classifier = student;
  without_classifier.fit_classifier = false;
  const TrainSummary unclassified = train(d, without_classifier);
  CHECK(unclassified.model.classifier().weights.size() == 0);
  CHECK(unclassified.model.regressor().weights == train(d, student).model.regressor().weights);

  // The student follows the teacher: against the same network fitted to the data alone,
  // its log C lies far closer to the teacher's between the data. Measured: 9.6e-5 against
  // 1.4e-3 (mean squared gap over the stable points of a grid of 441); the synthetic
  // labels taken from anywhere but the teacher (or none) leave the two alike.
  const TrainSummary alone = train(d, student);
  const double gap_distilled = mean_squared_log_gap(distilled.model, teacher.model);
  const double gap_alone = mean_squared_log_gap(alone.model, teacher.model);
  std::printf("mean squared log gap to the teacher: distilled %.3g, fitted alone %.3g\n",
              gap_distilled, gap_alone);
  CHECK(gap_distilled < 0.1 * gap_alone);

  // The report's fits are the student's on the real patterns: the held-out rows for test,
  // the other real rows for train (not the synthetic ones).
  const FitMetrics test = evaluate_fit(distilled.model, d, distilled.test_rows);
  CHECK(distilled.criterion().test.count == test.count);
  CHECK(distilled.criterion().test.nmse_log == test.nmse_log);
  std::size_t stable_fit_rows = 0;
  for (std::size_t r = 0; r < d.size(); ++r) {
    bool held_out = false;
    for (std::size_t t : distilled.test_rows) held_out = held_out || t == r;
    if (!held_out && d.stable[r]) ++stable_fit_rows;
  }
  CHECK(distilled.criterion().train.count == stable_fit_rows);
  CHECK(distilled.test_patterns == distilled.test_rows.size());
  CHECK(distilled.train_patterns == d.size() - distilled.test_rows.size());

  // The test rows reach neither fit: other criteria there leave every weight as it was.
  data::Dataset changed = d;
  for (std::size_t r : distilled.test_rows) {
    if (changed.stable[r]) changed.criterion[r] *= 10.0;
  }
  const TrainSummary again = distill(changed, student, options);
  CHECK(again.model.regressor().weights == distilled.model.regressor().weights);
  CHECK(again.model.classifier().weights == distilled.model.classifier().weights);

  // Bad options.
  DistillOptions none = options;
  none.patterns = 0;
  CHECK_THROWS_WITH(distill(d, student, none), "distillation patterns = 0: must be in 1..200000");
  DistillOptions bad_teacher = options;
  bad_teacher.teacher.committee = 0;
  CHECK_THROWS_WITH(distill(d, student, bad_teacher), "committee = 0");
  data::Dataset with_metrics = d;
  flextune_test::add_smooth_metrics(with_metrics);
  TrainOptions with_outputs = student;
  with_outputs.outputs = {"overshoot_percent"};
  CHECK_THROWS_WITH(distill(with_metrics, with_outputs, options),
                    "distillation fits the criterion alone");
  return flextune_test::report();
}
