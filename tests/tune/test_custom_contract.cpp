// A user's own objective through tune() and the learning loop: what it breaks of the
// Objective contract is never an answer. A negative J is a failed point (and the report says
// how many there were); when nothing settles, a stable design is shown before one that
// diverged; its evaluate_all is the one the batches go to, a batch answered with the wrong
// count is refused, and batches fill before any run is accepted; in a range a few ulps wide
// no gain is run twice. (Each case found by a hostile review; each check fails on the code
// before its fix.)
#include <flextune/tune/learn.hpp>
#include <flextune/tune/tune.hpp>

#include "check.hpp"

#include <atomic>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <string>

using namespace flextune;

namespace {

bool has_note(const tune::TuneSummary& s, const std::string& text) {
  for (const auto& n : s.notes) {
    if (n.find(text) != std::string::npos) return true;
  }
  return false;
}

tune::TuneRequest request_for(const tune::Objective& objective, tune::Strategy strategy) {
  tune::TuneRequest r;
  r.custom_oracle = &objective;
  r.gains = {"kvc"};
  r.lower = {0};
  r.upper = {1};
  r.strategy = strategy;
  return r;
}

constexpr tune::Strategy kStrategies[] = {tune::Strategy::oracle, tune::Strategy::learn};

// J = k − shift, "settled" everywhere: negative below k = shift.
class Shifted final : public tune::Objective {
 public:
  explicit Shifted(double shift) : Objective({"kvc"}), shift_(shift) {}
  tune::Evaluation evaluate(const double* g) const override {
    count();
    return {g[0] - shift_, {}, true, ""};
  }

 private:
  double shift_;
};

void negative_objective_is_no_answer() {
  for (const tune::Strategy strategy : kStrategies) {
    const std::string name(tune::strategy_name(strategy));
    // Negative everywhere: no answer (before: FEASIBLE with J = −1.4 through the learn
    // loop and the oracle strategy alike).
    const Shifted negative(2.0);
    const tune::TuneSummary none = tune::tune(request_for(negative, strategy));
    std::printf("%s, J < 0 everywhere: feasible %d, J %g\n", name.c_str(), none.feasible,
                none.objective_oracle);
    CHECK(!none.feasible);
    CHECK(has_note(none, "not a finite J >= 0: not a feasible design"));
    CHECK(has_note(none, "returned a negative J, taken as failed points"));
    // Negative below k = 0.5: the answer is the least J >= 0 (at k = 0.5), and the report
    // says that runs were refused.
    const Shifted half(0.5);
    const tune::TuneSummary some = tune::tune(request_for(half, strategy));
    std::printf("%s, J < 0 below 0.5: feasible %d, k %g, J %g\n", name.c_str(), some.feasible,
                some.gains[0], some.objective_oracle);
    CHECK(some.feasible && some.objective_oracle >= 0);
    CHECK(has_note(some, "returned a negative J, taken as failed points"));
  }
  // A J >= 0 everywhere has no such note.
  const Shifted zero_based(0.0);
  CHECK(!has_note(tune::tune(request_for(zero_based, tune::Strategy::learn)), "negative J"));
}

// Never settles: stable (J = 1 + k) on k < 0.2, diverged above.
class StableOnlyLow final : public tune::Objective {
 public:
  StableOnlyLow() : Objective({"kvc"}) {}
  tune::Evaluation evaluate(const double* g) const override {
    count();
    tune::Evaluation e;
    e.feasible = false;
    e.unsettled = g[0] < 0.2;
    e.objective = e.unsettled ? 1 + g[0] : std::numeric_limits<double>::infinity();
    e.reason = e.unsettled ? "did not settle" : "diverged";
    return e;
  }
};

void stable_design_shown_when_nothing_settles() {
  const StableOnlyLow objective;
  for (const tune::Strategy strategy : kStrategies) {
    tune::TuneRequest r = request_for(objective, strategy);
    r.oracle_budget = 12;
    const tune::TuneSummary s = tune::tune(r);
    std::printf("%s, nothing settles: k %g, stable %d\n",
                std::string(tune::strategy_name(strategy)).c_str(), s.gains[0], s.stable);
    // (Before: the learn loop showed its first run, the oracle strategy DIRECT's centre, 0.5:
    // both diverged, "unstable".)
    CHECK(!s.settled && !s.feasible);
    CHECK(s.stable && s.gains[0] < 0.2);
  }
}

// J = (k − 0.3)², with its own evaluate_all (counting its calls) that answers `drop` points
// fewer than asked.
class OwnBatches final : public tune::Objective {
 public:
  explicit OwnBatches(std::size_t drop) : Objective({"kvc"}), drop_(drop) {}
  tune::Evaluation evaluate(const double* g) const override {
    count();
    return {(g[0] - 0.3) * (g[0] - 0.3), {}, true, ""};
  }
  std::vector<tune::Evaluation> evaluate_all(
      const std::vector<std::vector<double>>& points) const override {
    ++batches_;
    std::vector<tune::Evaluation> all;
    for (std::size_t k = 0; k + drop_ < points.size(); ++k)
      all.push_back(evaluate(points[k].data()));
    return all;
  }
  long batches() const { return batches_.load(); }

 private:
  std::size_t drop_;
  mutable std::atomic<long> batches_{0};
};

void batches_go_to_its_evaluate_all() {
  const OwnBatches whole(0);
  tune::TuneRequest r = request_for(whole, tune::Strategy::learn);
  r.learn_batch = 2;
  const tune::TuneSummary s = tune::tune(r);
  std::printf("learn, batch 2: %ld batches for %ld runs\n", whole.batches(), s.oracle_evaluations);
  // (Before: 0, every point through evaluate() one at a time.) Every loop run came in a
  // batch; the report's own runs (the metrics, at most one or two) did not.
  CHECK(whole.batches() > 0);
  CHECK(s.feasible && std::fabs(s.gains[0] - 0.3) < 0.05);

  // One evaluation short: refused, naming both counts (before: a crash in the loop).
  const OwnBatches short_by_one(1);
  tune::LearnOptions o;
  o.lower = {0};
  o.upper = {1};
  CHECK_THROWS_WITH(tune::learn_minimize(short_by_one, o),
                    "the objective's evaluate_all returned 2 evaluations for 3 points");
  tune::TuneRequest t = request_for(short_by_one, tune::Strategy::learn);
  CHECK_THROWS_WITH(tune::tune(t),
                    "the custom objective's evaluate_all returned 2 evaluations for 3 points");
}

// J = 1 + k under "k" = |k − 0.63| <= 0.01, which the initial design misses: records each
// batch's size and whether a point meeting the bound had been run before it.
class NarrowBound final : public tune::Objective {
 public:
  NarrowBound() : Objective({"kvc"}, {"k"}) {}
  tune::Evaluation evaluate(const double* g) const override {
    count();
    return {1 + g[0], {std::fabs(g[0] - 0.63)}, true, ""};
  }
  std::vector<tune::Evaluation> evaluate_all(
      const std::vector<std::vector<double>>& points) const override {
    sizes_before_acceptance_.push_back(accepted_ ? 0 : points.size());
    std::vector<tune::Evaluation> all;
    for (const auto& p : points) {
      all.push_back(evaluate(p.data()));
      accepted_ = accepted_ || std::fabs(p[0] - 0.63) <= 0.01;
    }
    return all;
  }
  mutable std::vector<std::size_t> sizes_before_acceptance_;  // 0 once one was accepted
  mutable bool accepted_ = false;
};

void batches_are_full_before_a_run_is_accepted() {
  const NarrowBound objective;
  tune::LearnOptions o;
  o.lower = {0};
  o.upper = {1};
  o.requirement_bounds = {0.01};
  o.batch = 4;
  o.budget = 23;
  const tune::LearnResult r = tune::learn_minimize(objective, o);
  // After the initial design (3 runs), every batch until a run meets the bound holds 4
  // points (before: 1 each, the feasibility maximiser repeating a point already chosen).
  std::size_t full = 0, short_ones = 0;
  const auto& sizes = objective.sizes_before_acceptance_;
  for (std::size_t k = 1; k < sizes.size(); ++k) {
    if (sizes[k] == 4) ++full;
    if (sizes[k] != 0 && sizes[k] != 4 && k + 1 < sizes.size()) ++short_ones;
  }
  std::printf("batch 4 before acceptance: %zu full batches, %zu short, best k %g\n", full,
              short_ones, r.best.x[0]);
  CHECK(full >= 1);
  CHECK(short_ones == 0);
  CHECK(r.best.feasible && std::fabs(r.best.x[0] - 0.63) <= 0.01);
}

// J = k on a range four ulps wide: five gains exist, and each is run at most once
// (before: the loop ran distinct cube points that round to one gain, twice and more).
class UlpsWide final : public tune::Objective {
 public:
  UlpsWide() : Objective({"kvc"}) {}
  tune::Evaluation evaluate(const double* g) const override {
    count();
    ++runs_of_[g[0]];
    return {g[0], {}, true, ""};
  }
  mutable std::map<double, int> runs_of_;
};

void a_gain_is_run_once_in_a_tiny_range() {
  for (const tune::LearnModel model : {tune::LearnModel::committee, tune::LearnModel::kriging}) {
    const UlpsWide objective;
    tune::LearnOptions o;
    o.lower = {1};
    o.upper = {
        std::nextafter(std::nextafter(std::nextafter(std::nextafter(1.0, 2.0), 2.0), 2.0), 2.0)};
    o.model = model;
    const tune::LearnResult r = tune::learn_minimize(objective, o);
    int most = 0;
    for (const auto& [gain, runs] : objective.runs_of_) most = std::max(most, runs);
    std::printf("%s, range of 4 ulps: %zu gains run, each at most %d times, stop %s\n",
                std::string(tune::learn_model_name(model)).c_str(), objective.runs_of_.size(), most,
                std::string(tune::learn_stop_name(r.stop)).c_str());
    CHECK(most == 1);
    CHECK(r.best.feasible && r.best.x[0] == objective.runs_of_.begin()->first);
  }
}

}  // namespace

int main() {
  a_gain_is_run_once_in_a_tiny_range();
  batches_are_full_before_a_run_is_accepted();
  negative_objective_is_no_answer();
  stable_design_shown_when_nothing_settles();
  batches_go_to_its_evaluate_all();
  return flextune_test::report();
}
