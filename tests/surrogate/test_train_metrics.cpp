// The arm's metrics learnt from simulator runs: a model trained with outputs settling time,
// overshoot and peak |u| (their default fits) on 160 LHS patterns predicts them on 120
// fresh random patterns (another seed) to a measured accuracy, and gets most requirement
// verdicts right. Each bound is the figure measured on this build with about a factor 2
// to spare (data and training are deterministic; the factor covers other compilers'
// rounding, which moves the fits of a small committee).
#include <flextune/data/generate.hpp>
#include <flextune/surrogate/train.hpp>

#include "check.hpp"

#include <cmath>
#include <cstdio>

using namespace flextune;
using namespace flextune::surrogate;

namespace {

data::Dataset arm_data(std::size_t n, data::DesignKind design, std::uint64_t seed) {
  data::GenerateOptions g;
  g.n = n;
  g.design = design;
  g.seed = seed;
  g.record_metrics = true;
  g.threads = 2;
  return data::generate(g);
}

// Stable rows where the truth and the prediction fall on different sides of the bound.
std::size_t wrong_verdicts(const Model& model, std::size_t k, const data::Dataset& d, double bound,
                           std::size_t* stable) {
  const std::vector<double>& truth = *d.metric_column(model.output_names()[k]);
  std::size_t wrong = 0;
  *stable = 0;
  for (std::size_t r = 0; r < d.size(); ++r) {
    if (!d.stable[r]) continue;
    ++*stable;
    wrong += (truth[r] <= bound) != (model.predict_output(k, d.inputs[r].data()) <= bound);
  }
  return wrong;
}

}  // namespace

int main() {
  const data::Dataset train_set = arm_data(160, data::DesignKind::lhs, 5);
  const data::Dataset fresh = arm_data(120, data::DesignKind::random, 77);
  TrainOptions o;
  o.seed = 2;
  o.committee = 4;
  o.restarts = 1;
  o.test_fraction = 0;
  o.threads = 2;
  o.outputs = {"settling_time_s", "overshoot_percent", "peak_abs_command_V"};
  const TrainSummary t = train(train_set, o);
  std::printf("%s", t.full_report().c_str());

  // The NMSE on overshoot and peak |u| themselves is decided by the one or two runs near
  // the cliff (overshoot up to hundreds of per cent), so accuracy is checked on the scale
  // the networks fit (z = log(y + offset)), and on the verdicts. Measured on this build:
  //   settling_time_s     z: NMSE 0.089, r 0.956; y: NMSE 0.155; 8 of 120 verdicts wrong at 2.5 s
  //   overshoot_percent   z: NMSE 0.085, r 0.964;                1 wrong at 2 %
  //   peak_abs_command_V  z: NMSE 0.236, r 0.884;                2 wrong at 250 V
  struct Expect {
    const char* name;
    double max_nmse_z, min_r_z, max_nmse_y, bound;
    std::size_t max_wrong;
  };
  const Expect expected[] = {{"settling_time_s", 0.18, 0.91, 0.3, 2.5, 16},
                             {"overshoot_percent", 0.17, 0.93, 2.0, 2.0, 4},
                             {"peak_abs_command_V", 0.45, 0.78, 2.0, 250.0, 6}};
  for (const Expect& e : expected) {
    const std::size_t k = *t.model.find_output(e.name);
    const FitMetrics m = evaluate_fit(t.model, fresh, {}, k);
    std::size_t stable = 0;
    const std::size_t wrong = wrong_verdicts(t.model, k, fresh, e.bound, &stable);
    std::printf(
        "fresh %s (%s): %zu patterns, NMSE %.4g, r %.4f; transformed NMSE %.4g, r %.4f; "
        "verdict at %g wrong on %zu of %zu stable\n",
        e.name, t.model.outputs()[k].scaling.text().c_str(), m.count, m.nmse, m.r, m.nmse_log,
        m.r_log, e.bound, wrong, stable);
    CHECK(m.count >= 110);
    CHECK(m.nmse_log <= e.max_nmse_z);
    CHECK(m.r_log >= e.min_r_z);
    CHECK(m.nmse <= e.max_nmse_y);
    CHECK(wrong <= e.max_wrong);
  }
  return flextune_test::report();
}
