// Training options: every one finite and in range, the iteration cap bounds the
// classifier too, and a data set beyond max_patterns is refused before any work.
#include <flextune/surrogate/train.hpp>

#include "check.hpp"
#include "smooth_data.hpp"

#include <cmath>
#include <cstdio>
#include <limits>

using namespace flextune;
using namespace flextune::surrogate;

int main() {
  const double inf = std::numeric_limits<double>::infinity();
  TrainOptions o;
  const auto valid = [](const TrainOptions& t) {
    try {
      t.validate();
      return true;
    } catch (const std::invalid_argument&) {
      return false;
    }
  };
  CHECK(valid(o));
  o.classifier_weight_decay = inf;  // saved an untrained classifier
  CHECK_THROWS_WITH(
      o.validate(),
      "invalid training option classifier_weight_decay = inf: must be finite and >= 0");
  o = {};
  o.classifier_weight_decay = std::nan("");
  CHECK_THROWS_WITH(o.validate(), "classifier_weight_decay = nan: must be finite and >= 0");
  o = {};
  o.gradient_tolerance = inf;
  CHECK_THROWS_WITH(o.validate(), "gradient_tolerance = inf: must be finite and >= 0");
  o = {};
  o.max_iterations = 2'000'000;
  CHECK_THROWS_WITH(o.validate(), "max_iterations = 2000000: must be in 1..1000000");
  o = {};
  o.classifier_max_iterations = 0;
  CHECK_THROWS_WITH(o.validate(), "classifier_max_iterations = 0: must be in 1..1000000");
  o = {};
  o.max_patterns = 0;
  CHECK_THROWS_WITH(o.validate(), "max_patterns = 0: must be >= 1");
  o = {};
  o.weight_decay = -1e-3;
  CHECK_THROWS_WITH(o.validate(), "weight_decay = -0.001: must be finite and >= 0");
  o = {};
  o.weight_decay = std::nan("");
  CHECK_THROWS_WITH(o.validate(), "weight_decay = nan: must be finite and >= 0");
  o = {};
  o.weight_decay = 0.01;
  o.trainer = Trainer::lm;  // lm_fit has no decay term: it would be ignored silently
  CHECK_THROWS_WITH(o.validate(), "weight_decay = 0.01: only the scg trainer applies it");

  const data::Dataset d = flextune_test::smooth_dataset(120, data::DesignKind::lhs, 1, true);
  TrainOptions t;
  t.hidden = {4};
  t.committee = 1;
  t.restarts = 1;
  t.classifier_restarts = 1;
  t.log_offsets.clear();
  t.threads = 1;
  t.max_patterns = 119;
  CHECK_THROWS_WITH(train(d, t), "smooth: 120 patterns, more than max_patterns = 119");

  // --max-iterations 5: the classifier stops at 5 too (it ran its own 1000).
  t.max_patterns = 120;
  t.max_iterations = 5;
  const TrainSummary r = train(d, t);
  const auto& cls = r.model.info()["trainer"]["classifier"];
  CHECK(cls["kind"] == "mlp");
  CHECK(cls["iterations"].get<int>() <= 5);
  CHECK(r.model.info()["trainer"]["iterations"].get<int>() <= 5);

  // The regressor's weight decay is applied: a strong one shrinks the fitted weights (no
  // early stopping here, so the decay alone separates the two fits).
  TrainOptions w = t;
  w.max_iterations = 300;
  w.validation_fraction = 0;
  w.test_fraction = 0;
  const double free_norm = train(d, w).model.regressor().weights.squaredNorm();
  w.weight_decay = 1.0;
  const TrainSummary decayed = train(d, w);
  const double decayed_norm = decayed.model.regressor().weights.squaredNorm();
  std::printf("regressor |w|^2: %.4g without decay, %.4g with decay 1\n", free_norm, decayed_norm);
  CHECK(decayed_norm < 0.5 * free_norm);
  CHECK(decayed.model.info()["trainer"]["weight_decay"] == 1.0);
  return flextune_test::report();
}
