#include <flextune/surrogate/distill.hpp>

#include <flextune/data/design.hpp>

#include <algorithm>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace flextune::surrogate {

namespace {

// Upper bound of DistillOptions::patterns: train()'s default cap on a data set.
constexpr std::size_t kMaxSyntheticPatterns = 200'000;

// The synthetic design's seed, apart from every seed train() derives from the same user
// seed.
constexpr std::uint64_t kSyntheticSeedSalt = 0xD157'111Aull;

}  // namespace

void DistillOptions::validate() const {
  if (patterns < 1 || patterns > kMaxSyntheticPatterns) {
    throw std::invalid_argument("distillation patterns = " + std::to_string(patterns) +
                                ": must be in 1.." + std::to_string(kMaxSyntheticPatterns));
  }
  teacher.validate();
}

TrainSummary distill(const data::Dataset& all, const TrainOptions& student,
                     const DistillOptions& o) {
  o.validate();
  student.validate();
  if (!student.outputs.empty()) {
    throw std::invalid_argument("distillation fits the criterion alone; outputs '" +
                                student.outputs.front() +
                                "'... need train() (drop the outputs or the distillation)");
  }
  // train() drops failed rows too; its test rows index this view.
  const data::Dataset d = data::without_failed(all);

  TrainOptions teacher_options = o.teacher;
  teacher_options.seed = student.seed;
  teacher_options.test_fraction = student.test_fraction;
  teacher_options.log_offsets = student.log_offsets;
  teacher_options.threads = student.threads;
  teacher_options.progress = student.progress;
  teacher_options.outputs.clear();
  const TrainSummary teacher = train(d, teacher_options);

  // The student's data: the real non-test rows as they are, then the synthetic points
  // (the criterion alone: no metric columns, no reasons).
  std::vector<char> is_test(d.size(), 0);
  for (std::size_t r : teacher.test_rows) is_test[r] = 1;
  std::vector<std::size_t> real_rows;
  for (std::size_t r = 0; r < d.size(); ++r) {
    if (!is_test[r]) real_rows.push_back(r);
  }
  data::Dataset augmented = data::select_rows(d, real_rows);
  augmented.metric_names.clear();
  augmented.metric_values.clear();
  augmented.reason.clear();
  augmented.index.resize(augmented.size(), -1);
  const auto points = data::unit_design(data::DesignKind::lhs, o.patterns, d.domain.size(),
                                        student.seed ^ kSyntheticSeedSalt);
  std::size_t synthetic_stable = 0;
  for (const auto& u : points) {
    const std::vector<double> x = d.domain.from_unit(u);
    const bool stable = teacher.model.stable_probability(x.data()) >= 0.5;
    augmented.inputs.push_back(x);
    augmented.criterion.push_back(stable ? teacher.model.predict(x.data())
                                         : std::numeric_limits<double>::infinity());
    augmented.stable.push_back(stable ? 1 : 0);
    augmented.index.push_back(-1);
    synthetic_stable += stable ? 1 : 0;
  }

  TrainOptions student_options = student;
  student_options.test_fraction = 0.0;     // the test rows were taken out above
  student_options.fit_classifier = false;  // the teacher's is kept
  TrainSummary fitted = train(augmented, student_options);

  nlohmann::json info = fitted.model.info();
  const nlohmann::json& teacher_trainer = teacher.model.info()["trainer"];
  info["trainer"]["classifier"] = teacher_trainer["classifier"];
  info["distillation"] = {
      {"what",
       "regressor fitted to the real non-test patterns and to synthetic ones labelled by the "
       "teacher; classifier the teacher's"},
      {"teacher",
       {{"layers", teacher_trainer["layers"]},
        {"committee", teacher_trainer["committee"]},
        {"restarts", teacher_trainer["restarts"]},
        {"trainer", teacher_trainer["name"]}}},
      {"synthetic_patterns", o.patterns},
      {"synthetic_stable", synthetic_stable},
      {"synthetic_design", "lhs"},
      {"real_patterns", real_rows.size()}};
  info["provenance"] = teacher.model.info()["provenance"];

  TrainSummary report;
  report.model = Model(fitted.model.input_scaling(), fitted.model.outputs(),
                       teacher.model.classifier(), 1.0, info);
  OutputSummary os = fitted.outputs.front();
  os.train = evaluate_fit(report.model, d, real_rows);
  os.validation = FitMetrics{};
  os.test =
      teacher.test_rows.empty() ? FitMetrics{} : evaluate_fit(report.model, d, teacher.test_rows);
  report.outputs.push_back(std::move(os));
  report.class_train = teacher.class_train;
  report.class_test = teacher.class_test;
  report.train_patterns = real_rows.size();
  report.validation_patterns = 0;
  report.test_patterns = teacher.test_rows.size();
  report.regressor_time_s = teacher.regressor_time_s + fitted.regressor_time_s;
  report.classifier_time_s = teacher.classifier_time_s;
  report.test_rows = teacher.test_rows;
  report.wall_time_s = teacher.wall_time_s + fitted.wall_time_s;
  report.model.info()["metrics"] = report.to_json();
  return report;
}

}  // namespace flextune::surrogate
