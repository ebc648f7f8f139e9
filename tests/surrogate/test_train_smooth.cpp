// Both trainers fit a smooth two-input function to NMSE ≤ 1e-3 on fresh points and agree
// with each other; the feasibility classifier learns a boundary; training is
// deterministic for a seed and independent of the thread count.
#include <flextune/surrogate/metrics.hpp>
#include <flextune/surrogate/train.hpp>

#include "check.hpp"
#include "smooth_data.hpp"

#include <cmath>
#include <cstdio>
#include <limits>
#include <utility>

using namespace flextune;
using namespace flextune::surrogate;

namespace {

TrainOptions options(Trainer trainer) {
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
  // No output bound: the fit itself must be good, not a clamp to the training range.
  o.output_bound_margin = std::numeric_limits<double>::infinity();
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
  for (const Trainer trainer : {Trainer::scg, Trainer::lm}) {
    TrainOptions o = options(trainer);
    int calls = 0, last_done = 0, last_total = 0;
    o.progress = [&](int done, int total) {
      ++calls;
      CHECK(done == last_done + 1);  // one call per fit, in order
      last_done = done;
      last_total = total;
    };
    const TrainSummary r = train(train_set, o);
    CHECK(calls == 2 && last_done == 2 && last_total == 2);  // 2 restarts, no classifier
    const FitMetrics m = evaluate_fit(r.model, fresh);
    std::printf("%s: fresh NMSE(log C) %.3g, r %.6f, %.3f s\n", trainer_name(trainer).data(),
                m.nmse_log, m.r_log, r.wall_time_s);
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
    TrainOptions a = options(Trainer::scg), b = options(Trainer::scg);
    a.threads = 1;
    b.threads = 3;
    a.committee = b.committee = 2;
    const TrainSummary ra = train(train_set, a), rb = train(train_set, b);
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
    TrainOptions o = options(Trainer::scg);
    o.classifier_hidden = {6};
    // Enough weight decay to centre the boundary between the classes (measured: 1e-3
    // leaves it anywhere in the gap, 19/27 unstable flagged; 0.1 gives 27/27).
    o.classifier_weight_decay = 0.1;
    const TrainSummary r = train(with_cliff, o);
    const ClassMetrics c = evaluate_classifier(r.model, fresh_cliff);
    std::printf("classifier: %zu/%zu unstable flagged, %zu/%zu stable flagged\n",
                c.unstable_flagged, c.unstable, c.stable_flagged, c.stable);
    CHECK(c.unstable > 10);
    CHECK(c.unstable_flagged >= 0.9 * c.unstable);
    CHECK(c.stable_flagged <= 0.04 * c.stable);
    const FitMetrics m = evaluate_fit(r.model, fresh_cliff);
    CHECK(m.nmse_log <= 5e-3);
  }

  // Censoring, with the output bound off: unstable patterns enter as "log C ≥ the largest
  // stable log C". Here they are put where the smooth function is low (a < −0.5, log C
  // from −1.6 to 1.9 against a largest stable 2.57), so a fit that honours the bound must
  // rise there, and one that ignores the unstable patterns follows the function instead.
  {
    data::Dataset low_cliff = flextune_test::smooth_dataset(200, data::DesignKind::lhs, 2, false);
    double hi = -1e300;
    int unstable = 0;
    for (std::size_t i = 0; i < low_cliff.size(); ++i) {
      if (low_cliff.inputs[i][0] < -0.5) {
        low_cliff.stable[i] = 0;
        low_cliff.criterion[i] = std::numeric_limits<double>::infinity();
        ++unstable;
      } else {
        hi = std::max(hi, std::log(low_cliff.criterion[i]));
      }
    }
    const auto mean_shortfall = [&](const Model& model) {
      double sum = 0;
      for (std::size_t i = 0; i < low_cliff.size(); ++i) {
        if (!low_cliff.stable[i]) {
          sum += std::max(0.0, hi - model.predict_log(low_cliff.inputs[i].data()));
        }
      }
      return sum / unstable;
    };
    TrainOptions o = options(Trainer::scg);
    o.classifier_hidden = {6};
    const double censored = mean_shortfall(train(low_cliff, o).model);
    o.censored_unstable = false;
    const double free = mean_shortfall(train(low_cliff, o).model);
    std::printf(
        "%d unstable patterns: mean shortfall of the prediction below the largest "
        "stable log C %.2f (%.3f) censored, %.3f without\n",
        unstable, hi, censored, free);
    CHECK(unstable >= 40);
    CHECK(censored <= 0.05);  // measured 0.009: the bound holds to the fit's error
    CHECK(free >= 1.3);       // measured 2.6
  }

  // Misuse names the option.
  {
    TrainOptions o = options(Trainer::scg);
    CHECK_THROWS_WITH(parse_trainer("adam"), "unknown trainer 'adam' (expected scg or lm)");
    CHECK(parse_trainer("lm") == Trainer::lm && parse_trainer("scg") == Trainer::scg);
    o.hidden = {0};
    CHECK_THROWS_WITH(train(train_set, o), "hidden = 0");
    o = options(Trainer::scg);
    o.test_fraction = 1.5;
    CHECK_THROWS_WITH(train(train_set, o), "test_fraction = 1.5");
  }
  return flextune_test::report();
}
