// Both trainers fit a smooth two-input function to NMSE ≤ 1e-3 on fresh points and agree
// with each other; the feasibility classifier learns a boundary; training is
// deterministic for a seed and independent of the thread count.
#include <flextune/surrogate/metrics.hpp>
#include <flextune/surrogate/train.hpp>

#include "check.hpp"
#include "smooth_data.hpp"

#include <cmath>
#include <cstdio>

using namespace flextune;
using namespace flextune::surrogate;

namespace {

TrainOptions options(const std::string& trainer) {
  TrainOptions o;
  o.hidden = {8};
  o.trainer = trainer;
  o.seed = 3;
  o.restarts = 2;
  o.committee = 1;
  o.test_fraction = 0.0;
  o.validation_fraction = 0.2;
  o.max_iterations = 3000;
  o.patience = 300;
  o.log_offsets.clear();
  o.threads = 2;
  return o;
}

}  // namespace

int main() {
  const data::Dataset train_set =
      flextune_test::smooth_dataset(150, data::DesignKind::lhs, 1, false);
  const data::Dataset fresh =
      flextune_test::smooth_dataset(200, data::DesignKind::random, 99, false);

  std::vector<double> truth;
  for (const auto& x : fresh.inputs) truth.push_back(flextune_test::smooth_log_c(x[0], x[1]));
  std::vector<std::vector<double>> predictions;
  for (const std::string trainer : {"scg", "lm"}) {
    TrainOptions o = options(trainer);
    int calls = 0, last_done = 0, last_total = 0;
    o.progress = [&](int done, int total) {
      ++calls;
      CHECK(done == last_done + 1);  // one call per fit, in order
      last_done = done;
      last_total = total;
    };
    const TrainReport r = train(train_set, o);
    CHECK(calls == 2 && last_done == 2 && last_total == 2);  // 2 restarts, no classifier
    const FitMetrics m = evaluate_fit(r.model, fresh);
    std::printf("%s: fresh NMSE(log C) %.3g, r %.6f, %.3f s\n", trainer.c_str(), m.nmse_log,
                m.r_log, r.wall_time_s);
    CHECK(m.nmse_log <= 1e-3);
    CHECK(m.r_log >= 0.999);
    CHECK(r.model.classifier().sizes().empty());  // no unstable pattern: constant
    CHECK(r.model.stable_probability(fresh.inputs[0].data()) == 1.0);
    std::vector<double> p;
    for (const auto& x : fresh.inputs) p.push_back(r.model.predict_log(x.data()));
    predictions.push_back(p);
  }
  // The two trainers agree: their difference is small against the function's spread.
  CHECK(nmse(predictions[0], predictions[1]) <= 2e-3);

  // Deterministic for a seed, whatever the thread count.
  {
    TrainOptions a = options("scg"), b = options("scg");
    a.threads = 1;
    b.threads = 3;
    a.committee = b.committee = 2;
    const TrainReport ra = train(train_set, a), rb = train(train_set, b);
    // Everything but the measured training time.
    nlohmann::json ja = ra.model.to_json(), jb = rb.model.to_json();
    ja.erase("metrics");
    jb.erase("metrics");
    CHECK(ja == jb);
  }

  // With an unstable corner: the regressor is fitted on the stable patterns (the
  // unstable ones as censored lower bounds), the classifier separates the two.
  {
    const data::Dataset with_cliff =
        flextune_test::smooth_dataset(200, data::DesignKind::lhs, 2, true);
    const data::Dataset fresh_cliff =
        flextune_test::smooth_dataset(300, data::DesignKind::random, 98, true);
    TrainOptions o = options("scg");
    o.classifier_hidden = {6};
    // Enough weight decay to centre the boundary between the classes (measured: 1e-3
    // leaves it anywhere in the gap, 19/27 unstable flagged; 0.1 gives 27/27).
    o.classifier_weight_decay = 0.1;
    const TrainReport r = train(with_cliff, o);
    const ClassMetrics c = evaluate_classifier(r.model, fresh_cliff);
    std::printf("classifier: %zu/%zu unstable flagged, %zu/%zu stable flagged\n",
                c.unstable_flagged, c.unstable, c.stable_flagged, c.stable);
    CHECK(c.unstable > 10);
    CHECK(c.unstable_flagged >= 0.9 * c.unstable);
    CHECK(c.stable_flagged <= 0.04 * c.stable);
    const FitMetrics m = evaluate_fit(r.model, fresh_cliff);
    CHECK(m.nmse_log <= 5e-3);
    // Predictions stay within the training range of log C.
    double hi = -1e300;
    for (std::size_t i = 0; i < with_cliff.size(); ++i) {
      if (with_cliff.stable[i]) hi = std::max(hi, std::log(with_cliff.criterion[i]));
    }
    const double corner[2] = {1.0, 2.0};
    CHECK(r.model.predict_log(corner) <= hi + 1e-12);
  }

  // Misuse names the option.
  {
    TrainOptions o = options("scg");
    o.trainer = "adam";
    CHECK_THROWS_WITH(train(train_set, o), "trainer = 'adam'");
    o = options("scg");
    o.hidden = {0};
    CHECK_THROWS_WITH(train(train_set, o), "hidden = 0");
    o = options("scg");
    o.test_fraction = 1.5;
    CHECK_THROWS_WITH(train(train_set, o), "test_fraction = 1.5");
  }
  return flextune_test::report();
}
