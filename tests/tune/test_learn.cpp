// The learning loop (tune/learn.hpp) and its committee (surrogate/anchored_committee.hpp):
// analytic objectives with known minima, the stability cliff, a requirement, the
// budget, no point run twice, the same answer from the same seed, the arm through tune().
#include <flextune/data/design.hpp>
#include <flextune/surrogate/anchored_committee.hpp>
#include <flextune/tune/learn.hpp>
#include <flextune/tune/tune.hpp>

#include "../check.hpp"
#include "../dense_optimum.hpp"

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <mutex>
#include <vector>

using namespace flextune;

namespace {

// J(g) = 1 + (g − centre)² on one gain; infeasible (as an unstable run) above `cliff`;
// requirement value g.
class Bowl final : public tune::Objective {
 public:
  Bowl(double centre, double cliff, bool requirement)
      : Objective({"kvc"},
                  requirement ? std::vector<std::string>{"g"} : std::vector<std::string>{}),
        centre_(centre),
        cliff_(cliff),
        requirement_(requirement) {}
  tune::Evaluation evaluate(const double* g) const override {
    count();
    tune::Evaluation e;
    e.feasible = g[0] <= cliff_;
    e.objective = e.feasible ? 1 + (g[0] - centre_) * (g[0] - centre_) : INFINITY;
    if (!e.feasible) e.reason = "beyond the cliff";
    if (requirement_) e.requirement_values = {g[0]};
    return e;
  }

 private:
  double centre_, cliff_;
  bool requirement_;
};

// J = 1 + shape(g) on one gain, settled only below `cliff`.
class Shape final : public tune::Objective {
 public:
  Shape(double (*shape)(double), double cliff) : Objective({"kvc"}), shape_(shape), cliff_(cliff) {}
  tune::Evaluation evaluate(const double* g) const override {
    count();
    tune::Evaluation e;
    e.feasible = g[0] < cliff_;
    e.objective = e.feasible ? 1 + shape_(g[0]) : INFINITY;
    return e;
  }

 private:
  double (*shape_)(double);
  double cliff_;
};

// Passes every run to the objective it wraps, through whichever entry the loop calls
// (evaluate or the batch's evaluate_all), and keeps every gains vector it was given, in
// order: the oracle runs the loop asked for, counted outside the loop.
class Counted final : public tune::Objective {
 public:
  explicit Counted(const tune::Objective& inner)
      : Objective(inner.gain_names(), inner.requirement_names()), inner_(inner) {}
  tune::Evaluation evaluate(const double* g) const override {
    keep(g);
    return inner_.evaluate(g);
  }
  std::vector<tune::Evaluation> evaluate_all(
      const std::vector<std::vector<double>>& points) const override {
    for (const auto& p : points) keep(p.data());
    return inner_.evaluate_all(points);
  }
  const std::vector<std::vector<double>>& asked() const { return asked_; }
  /// The first gain of each run, in order.
  std::vector<double> first_gains() const {
    std::vector<double> v;
    for (const auto& g : asked_) v.push_back(g[0]);
    return v;
  }

 private:
  void keep(const double* g) const {
    count();
    const std::lock_guard<std::mutex> lock(mutex_);
    asked_.emplace_back(g, g + dimension());
  }
  const tune::Objective& inner_;
  mutable std::mutex mutex_;
  mutable std::vector<std::vector<double>> asked_;
};

tune::LearnOptions unit_box() {
  tune::LearnOptions o;
  o.lower = {0};
  o.upper = {1};
  o.budget = 30;
  return o;
}

// The same box through tune(): the learn strategy on one gain, kvc in [0, 1].
tune::TuneRequest unit_box_request(const tune::Objective& objective) {
  tune::TuneRequest r;
  r.custom_oracle = &objective;
  r.gains = {"kvc"};
  r.lower = {0};
  r.upper = {1};
  r.strategy = tune::Strategy::learn;
  return r;
}

// No gains vector asked for twice: no two runs closer than 1e-9 of the box in every gain
// (the loop's own test of "the same point", kSamePoint in learn.cpp, on the unit box).
bool none_twice(const Counted& runs) {
  const auto& a = runs.asked();
  for (std::size_t i = 0; i < a.size(); ++i) {
    for (std::size_t j = i + 1; j < a.size(); ++j) {
      double d = 0;
      for (std::size_t k = 0; k < a[i].size(); ++k) d = std::max(d, std::fabs(a[i][k] - a[j][k]));
      if (d < 1e-9) {
        std::fprintf(stderr, "runs %zu and %zu are the same point (%.17g, %.17g)\n", i, j, a[i][0],
                     a[j][0]);
        return false;
      }
    }
  }
  return true;
}

// Exact observations: the members agree at them (each fitted within 1e-3 of the target)
// and disagree between and beyond them; a lower-bound observation is respected.
void committee_interpolates_and_spreads() {
  Eigen::MatrixXd X(1, 4);
  X << -1, -0.4, 0.3, 0.5;
  Eigen::VectorXd y(4);
  y << 2.0, 0.5, 0.8, 5.0;
  const std::vector<bool> lower = {false, false, false, true};
  surrogate::AnchoredCommittee c;
  surrogate::AnchoredCommitteeOptions o;
  c.fit(X, y, lower, o, false);
  for (int k = 0; k < 3; ++k) {
    const double x = X(0, k);
    CHECK_NEAR(c.predict(&x).mean, y(k), 0, 1e-3);
    CHECK(c.predict(&x).std < 1e-2);
  }
  const double at_bound = 0.5, between = -0.7, beyond = 1.0;
  CHECK(c.predict(&at_bound).mean >= 5.0 - 1e-3);
  CHECK(c.predict(&between).std > 10 * c.predict(&X(0, 1)).std);
  CHECK(c.predict(&beyond).std > 0.05);
  surrogate::AnchoredCommitteeOptions bad;
  bad.members = 1;
  CHECK_THROWS_WITH(c.fit(X, y, lower, bad, false), "members = 1: must be >= 2");
}

// The minimum of a bowl inside the box, a stated stop, nothing asked twice.
void finds_interior_minimum() {
  const Bowl bowl(0.3, 2.0, false);
  const Counted runs(bowl);
  const tune::LearnResult r = tune::learn_minimize(runs, unit_box());
  CHECK(r.best.feasible);
  CHECK_NEAR(r.best.x[0], 0.3, 0, 0.03);  // J within 0.1 % of 1: |g − 0.3| ≤ 0.032
  CHECK(r.best.objective <= 1.001);
  CHECK(r.stop == tune::LearnStop::converged);
  CHECK(r.best.evaluations < 30);
  CHECK(r.best.evaluations == runs.evaluations());
  CHECK(bowl.evaluations() == runs.evaluations());
  CHECK(none_twice(runs));
  CHECK(static_cast<long>(r.best_after.size()) == runs.evaluations());
  CHECK(r.best_after.back() == r.best.objective);
}

// The bowl's centre beyond the cliff: the best is the settled point next to it.
void stops_at_the_cliff() {
  const Bowl bowl(0.8, 0.55, false);
  const Counted runs(bowl);
  const tune::LearnResult r = tune::learn_minimize(runs, unit_box());
  CHECK(r.best.feasible);
  CHECK(r.best.x[0] <= 0.55);
  CHECK_NEAR(r.best.x[0], 0.55, 0, 0.02);
  CHECK(none_twice(runs));
  long beyond = 0;
  for (double g : runs.first_gains()) beyond += g > 0.55 ? 1 : 0;
  // Measured: 9 of 13 runs beyond the cliff (the initial design's among them); without the
  // settling committee the loop keeps asking there and spends the budget (26 of 30).
  CHECK(beyond <= 12);
  CHECK(r.stop != tune::LearnStop::budget);
}

// A requirement g ≤ 0.2 with the bowl's centre at 0.3: the answer meets it, on it.
void meets_a_requirement() {
  const Bowl bowl(0.3, 2.0, true);
  tune::LearnOptions o = unit_box();
  o.requirement_bounds = {0.2};
  const tune::LearnResult r = tune::learn_minimize(bowl, o);
  CHECK(r.best.feasible);
  CHECK(r.best.x[0] <= 0.2);
  CHECK_NEAR(r.best.x[0], 0.2, 0, 0.02);
  CHECK(r.best.violation == 0);
}

// J = 1 + (g − 0.3)² with the requirement g ≤ 0.2137 read on a grid of 1e-3 (as settling
// times are read on the metrics' grid): a step aimed exactly at the bound lands a grid step
// beyond it, fails, and the region shrinks. The loop aims inside by its margin (learn.cpp,
// kRequirementMargin), so it ends next to the bound. Measured: the committee at 0.2129
// (without the margin 0.2015, 12 grid steps short), kriging at 0.2118.
class GridRequirement final : public tune::Objective {
 public:
  GridRequirement() : Objective({"kvc"}, {"g"}) {}
  tune::Evaluation evaluate(const double* g) const override {
    count();
    tune::Evaluation e;
    e.feasible = true;
    e.objective = 1 + (g[0] - 0.3) * (g[0] - 0.3);
    e.requirement_values = {std::ceil(g[0] * 1000 - 1e-9) / 1000};
    return e;
  }
};

void meets_a_grid_requirement() {
  for (const tune::LearnModel model : {tune::LearnModel::committee, tune::LearnModel::kriging}) {
    tune::LearnOptions o = unit_box();
    o.model = model;
    o.requirement_bounds = {0.2137};
    const GridRequirement objective;
    const tune::LearnResult r = tune::learn_minimize(objective, o);
    CHECK(r.best.feasible);
    CHECK(r.best.requirement_values[0] <= 0.2137);
    CHECK_NEAR(r.best.x[0], 0.2137, 0, 0.0025);
    CHECK(r.stop != tune::LearnStop::radius);
  }
}

// J = 1 + |g − (0.9, 0.9)|² on two gains with the requirement |g − (0.3, 0.4)| / 0.05 ≤ 1: a
// disk of radius 0.05 that the initial design (6 runs) misses. Before an accepted run, the
// loop alternates restoring steps (the trust region on log J + penalty × violation around
// the least violating run) with the probability of feasibility. Measured, seed 1: the first
// accepted run is the 8th with either model (the probability alone: the 13th with the
// committee, the 10th with kriging), and the answer is on the disk's edge nearest (0.9, 0.9).
class Disk final : public tune::Objective {
 public:
  Disk() : Objective({"a", "b"}, {"r"}) {}
  tune::Evaluation evaluate(const double* g) const override {
    count();
    tune::Evaluation e;
    e.feasible = true;
    e.objective = 1 + (g[0] - 0.9) * (g[0] - 0.9) + (g[1] - 0.9) * (g[1] - 0.9);
    e.requirement_values = {std::hypot(g[0] - 0.3, g[1] - 0.4) / 0.05};
    return e;
  }
};

void restores_feasibility() {
  // The closest point of the disk to (0.9, 0.9): J = 1 + (|(0.6, 0.5)| − 0.05)².
  const double j_star = 1 + std::pow(std::hypot(0.6, 0.5) - 0.05, 2);
  for (const tune::LearnModel model : {tune::LearnModel::committee, tune::LearnModel::kriging}) {
    tune::LearnOptions o;
    o.lower = {0, 0};
    o.upper = {1, 1};
    o.budget = 60;
    o.model = model;
    o.requirement_bounds = {1.0};
    const tune::LearnResult r = tune::learn_minimize(Disk(), o);
    std::size_t first = r.best_after.size();
    for (std::size_t k = 0; k < r.best_after.size(); ++k) {
      if (std::isfinite(r.best_after[k])) {
        first = k + 1;
        break;
      }
    }
    CHECK(first <= 8);
    CHECK(r.restoring_steps >= 1);
    CHECK(r.best.feasible);
    CHECK_NEAR(r.best.objective, j_star, 1e-3, 0);
  }
}

// J = 1 + |g − (0.9, 0.9)|² on two gains under a "settling time" that is a staircase of
// x = (a + b − 1)/0.2, as the arm's settling time jumps by half a period when a peak crosses
// the band's edge: 1 + 0.3·⌈x⌉ ≤ 1 exactly where x ≤ 0, the line a + b = 1 and below. The
// objective also reports x as the requirement's own excess (continuous, of the same sign),
// as the oracle reports its settling-bound excess, and the loop models it in place of the
// staircase. J* = 1.32 at (0.5, 0.5). Measured, seed 1:
// with the excess, the committee 3.2e-4 above J* in 14 runs and kriging 4.1e-4 in 8; with
// the staircase alone both stop 2.0 % above it (14 and 7 runs).
class SettlingStaircase final : public tune::Objective {
 public:
  /// excess_sign: +1 the true excess, −1 one of the wrong sign (an oracle measuring it
  /// for another bound), 0 none.
  explicit SettlingStaircase(int excess_sign)
      : Objective({"a", "b"}, {"settling_time_s"}), excess_sign_(excess_sign) {}
  tune::Evaluation evaluate(const double* g) const override {
    count();
    tune::Evaluation e;
    e.feasible = true;
    e.objective = 1 + (g[0] - 0.9) * (g[0] - 0.9) + (g[1] - 0.9) * (g[1] - 0.9);
    const double x = (g[0] + g[1] - 1) / 0.2;
    e.requirement_values = {1 + 0.3 * std::ceil(x)};
    if (excess_sign_ != 0) e.requirement_excess = {excess_sign_ * x};
    return e;
  }

 private:
  int excess_sign_;
};

void models_the_continuous_settling_excess() {
  tune::LearnOptions o;
  o.lower = {0, 0};
  o.upper = {1, 1};
  o.budget = 60;
  o.requirement_bounds = {1.0};
  for (const tune::LearnModel model : {tune::LearnModel::committee, tune::LearnModel::kriging}) {
    o.model = model;
    const tune::LearnResult r = tune::learn_minimize(SettlingStaircase(+1), o);
    std::printf("settling staircase, %s: %zu runs, J/J* - 1 = %.3g\n",
                std::string(tune::learn_model_name(model)).c_str(), r.best_after.size(),
                r.best.objective / 1.32 - 1);
    CHECK(r.best.feasible);
    CHECK(r.best.requirement_values[0] <= 1.0);
    CHECK_NEAR(r.best.objective, 1.32, 1e-3, 0);
    CHECK(r.best_after.size() <= (model == tune::LearnModel::kriging ? 10u : 16u));
  }
  CHECK_THROWS_WITH(tune::learn_minimize(SettlingStaircase(-1), o),
                    "requirement settling_time_s: the objective's own excess");
}

// J = 2·max(0, g − 0.5): zero on [0, 0.5], under g ≤ `bound`. An accepted run with J = 0 ends
// the loop (LearnStop::zero_objective): nothing can do better. Measured without that stop:
// the committee spent 21 runs and kriging its 30 after J = 0 at the second run.
class ZeroBelowHalf final : public tune::Objective {
 public:
  explicit ZeroBelowHalf(double bound) : Objective({"kvc"}, {"g"}), bound_(bound) {}
  tune::Evaluation evaluate(const double* g) const override {
    count();
    tune::Evaluation e;
    e.feasible = true;
    e.objective = 2 * std::max(0.0, g[0] - 0.5);
    e.requirement_values = {g[0]};
    return e;
  }
  double bound() const { return bound_; }

 private:
  double bound_;
};

void stops_at_a_zero_objective() {
  for (const tune::LearnModel model : {tune::LearnModel::committee, tune::LearnModel::kriging}) {
    for (const double bound : {1.0, 0.05}) {
      const ZeroBelowHalf zero(bound);
      tune::LearnOptions o = unit_box();
      o.model = model;
      o.requirement_bounds = {bound};
      const tune::LearnResult r = tune::learn_minimize(zero, o);
      CHECK(r.stop == tune::LearnStop::zero_objective);
      CHECK(r.best.feasible && r.best.objective == 0 && r.best.x[0] <= std::min(bound, 0.5));
      // It stops at the first iteration after the first accepted zero (or after the initial
      // design, when that holds one).
      std::size_t first_zero = 0;
      while (first_zero < r.best_after.size() && r.best_after[first_zero] != 0) ++first_zero;
      CHECK(r.best_after.size() ==
            std::max(first_zero + 1, static_cast<std::size_t>(tune::initial_design_size(1))));
      std::printf("zero objective, %s, bound %g: %zu runs, the first zero at run %zu\n",
                  std::string(tune::learn_model_name(model)).c_str(), bound, r.best_after.size(),
                  first_zero + 1);
    }
  }
  CHECK(tune::learn_stop_name(tune::LearnStop::zero_objective) == "zero-objective");
  // Through tune(): the stage's termination is the loop's convergence, not the budget.
  const ZeroBelowHalf zero(1.0);
  const tune::TuneSummary s = tune::tune(unit_box_request(zero));
  CHECK(s.feasible && s.objective_oracle == 0);
  CHECK(s.learn->stop == tune::LearnStop::zero_objective);
  CHECK(s.stages.size() == 1 && s.stages[0].termination == tune::Termination::converged);
  CHECK(s.to_json()["learn"]["stop"] == "zero-objective");
  CHECK(s.to_json()["termination"] == "converged");
}

// J = 1 + (a − 0.9)² + (b − 0.9)² under two requirements: "stairs" = 1 + 0.3·⌈(a − 0.5)/0.2⌉
// ≤ 1 (a ≤ 0.5), with its own excess (a − 0.5)/0.2, and "b" = b ≤ 0.7, without one. `own`
// selects what the objective reports as its own excesses: "right" as above; "short" one
// entry for the two; "minus-inf" −∞ wherever the stairs hold.
class TwoRequirements final : public tune::Objective {
 public:
  explicit TwoRequirements(std::string own)
      : Objective({"kp", "kd"}, {"stairs", "b"}), own_(std::move(own)) {}
  tune::Evaluation evaluate(const double* g) const override {
    count();
    tune::Evaluation e;
    e.feasible = true;
    e.objective = 1 + (g[0] - 0.9) * (g[0] - 0.9) + (g[1] - 0.9) * (g[1] - 0.9);
    const double x = (g[0] - 0.5) / 0.2;
    e.requirement_values = {1 + 0.3 * std::ceil(x), g[1]};
    const double none = std::numeric_limits<double>::quiet_NaN();
    if (own_ == "right") e.requirement_excess = {x, none};
    if (own_ == "short") e.requirement_excess = {x};
    if (own_ == "minus-inf") e.requirement_excess = {x <= 0 ? -INFINITY : x, none};
    return e;
  }

 private:
  std::string own_;
};

// An objective's own excess goes with its requirement: through tune(), a custom objective's
// requirements bounded in another order or in part (each own excess follows its name), one
// of −∞ (clamped, so that kriging can fit it), and a count that is neither one per
// requirement nor none (refused).
void own_excess_follows_its_requirement() {
  const TwoRequirements right("right");
  tune::TuneRequest r;
  r.custom_oracle = &right;
  r.gains = {"kp", "kd"};  // a and b (tune() knows the arm's gain names only)
  r.lower = {0, 0};
  r.upper = {1, 1};
  r.strategy = tune::Strategy::learn;
  r.learn_model = tune::LearnModel::kriging;
  r.oracle_budget = 60;
  // Reversed: J* = 1.2 at (0.5, 0.7). In part (the stairs alone): J* = 1.16 at (0.5, 0.9).
  for (const auto& [requirements, j_star] :
       {std::pair{std::vector<tune::Requirement>{{"b", 0.7}, {"stairs", 1.0}}, 1.2},
        std::pair{std::vector<tune::Requirement>{{"stairs", 1.0}}, 1.16}}) {
    r.requirements = requirements;
    const tune::TuneSummary s = tune::tune(r);
    CHECK(s.feasible);
    CHECK_NEAR(s.objective_oracle, j_star, 1e-3, 0);
  }
  tune::LearnOptions o;
  o.lower = {0, 0};
  o.upper = {1, 1};
  o.budget = 60;
  o.requirement_bounds = {1.0, 0.7};
  o.model = tune::LearnModel::kriging;
  const tune::LearnResult minus_inf = tune::learn_minimize(TwoRequirements("minus-inf"), o);
  CHECK(minus_inf.best.feasible);
  CHECK_NEAR(minus_inf.best.objective, 1.2, 1e-2, 0);
  CHECK_THROWS_WITH(tune::learn_minimize(TwoRequirements("short"), o),
                    "the objective returned 1 own requirement excesses for 2 requirements");
  const TwoRequirements short_excess("short");
  r.custom_oracle = &short_excess;
  CHECK_THROWS_WITH(tune::tune(r),
                    "the custom objective returned 1 own requirement excesses for its 2 names");
}

void budget_and_seed() {
  const Bowl small(0.3, 2.0, false);
  tune::LearnOptions o = unit_box();
  o.budget = 4;
  const tune::LearnResult r = tune::learn_minimize(small, o);
  CHECK(r.stop == tune::LearnStop::budget);
  CHECK(small.evaluations() == 4);
  // The same seed, the same points in the same order (the committee is fitted on several
  // threads; its members are placed by index).
  const Bowl bowl(0.3, 2.0, false);
  const Counted a(bowl), b(bowl);
  (void)tune::learn_minimize(a, unit_box());
  // The progress callback (the command line's progress line) sees every run as it is
  // made and leaves the path as it was.
  tune::LearnOptions reporting = unit_box();
  std::vector<std::pair<int, int>> reported;
  reporting.progress = [&](int runs, int budget) { reported.emplace_back(runs, budget); };
  const tune::LearnResult rb = tune::learn_minimize(b, reporting);
  CHECK(a.asked() == b.asked());
  CHECK(!reported.empty() && reported.front().first == 3);  // the initial design
  CHECK(!reported.empty() && reported.back().first == rb.best.evaluations);
  for (std::size_t k = 0; k < reported.size(); ++k) {
    CHECK(reported[k].second == reporting.budget);
    if (k > 0) CHECK(reported[k].first == reported[k - 1].first + 1);  // batch 1
  }
  // The initial design: data::unit_design's Latin hypercube for the seed, drawn by the
  // project's generator (its stream fixed by the standard, its conversions by design.cpp):
  // these values with every standard library, where <random>'s distributions are not.
  const auto design = data::unit_design(data::DesignKind::lhs, 3, 1, 1);
  const double pinned[] = {0.93441210738909675, 0.49153126856185447, 0.089979834719826804};
  for (std::size_t k = 0; k < 3; ++k) {
    CHECK(a.asked()[k][0] == design[k][0]);
    CHECK(design[k][0] == pinned[k]);
  }
  tune::LearnOptions other = unit_box();
  other.seed = 2;
  const Counted c(bowl);
  (void)tune::learn_minimize(c, other);
  CHECK(c.asked().front() != a.asked().front());
  tune::LearnOptions bad = unit_box();
  bad.batch = 0;
  CHECK_THROWS_WITH(tune::learn_minimize(a, bad), "batch = 0: must be in 1..64");
  bad = unit_box();
  bad.budget = 1;
  CHECK_THROWS_WITH(tune::learn_minimize(a, bad), "budget = 1: must be >= 2");
  bad = unit_box();
  bad.initial_points = 40;
  CHECK_THROWS_WITH(tune::learn_minimize(a, bad), "initial_points = 40: must be in 0..budget");
  // Through tune(): a budget that leaves the model no point is said to, with the budget
  // that would (a design of 3 for one gain); a budget of 4 is not.
  for (const int budget : {2, 3, 4}) {
    tune::TuneRequest r = unit_box_request(bowl);
    r.oracle_budget = budget;
    const tune::TuneSummary s = tune::tune(r);
    bool cut = false, no_point = false;
    for (const std::string& n : s.notes) {
      cut = cut || n.find("the design was cut to 2 runs") != std::string::npos;
      no_point = no_point || n.find(
                                 "the model chose no point (the answer is the design's best "
                                 "run; a budget of 4 or more") != std::string::npos;
    }
    CHECK(cut == (budget == 2));
    CHECK(no_point == (budget < 4));
  }
}

// A batch of 3 per iteration: still the minimum, still nothing twice.
void batches() {
  const Bowl bowl(0.3, 2.0, false);
  const Counted runs(bowl);
  tune::LearnOptions o = unit_box();
  o.batch = 3;
  const tune::LearnResult r = tune::learn_minimize(runs, o);
  CHECK(r.best.objective <= 1.001);
  CHECK(none_twice(runs));
}

// Nothing asked for twice where it takes the loop's guards. Each case asked for a run it had
// made with a guard broken (measured): the first two with the loop as it was before (no check
// on the step without an accepted run; a batch's points compared exactly), the first, third
// and fourth with known() answering "no" always.
void never_asks_twice() {
  // No accepted run at all (g <= -1 holds nowhere in [0, 1]): the probability is 0 wherever
  // the committees have seen, DIRECT-L keeps its first point, 0.5, and the loop asked for
  // it again and again (now: the largest hole of the cube instead).
  {
    const Bowl bowl(0.3, 2.0, true);
    const Counted runs(bowl);
    tune::LearnOptions o = unit_box();
    o.requirement_bounds = {-1};
    const tune::LearnResult r = tune::learn_minimize(runs, o);
    CHECK(r.stop == tune::LearnStop::budget);
    CHECK(!r.best.feasible);
    CHECK(runs.evaluations() == 30);
    CHECK(none_twice(runs));
  }
  // A staircase in batches of 3: two of a batch's maximisers 2e-16 apart, which the batch
  // compared exactly (two runs of one point).
  {
    const Shape stairs([](double g) { return std::floor(10 * g) / 10; }, 2.0);
    const Counted runs(stairs);
    tune::LearnOptions o = unit_box();
    o.batch = 3;
    (void)tune::learn_minimize(runs, o);
    CHECK(none_twice(runs));
  }
  // Settled only below g = 0.001, at the edge of the box: trust-region steps and probes
  // that fall on runs made.
  {
    const Shape edge([](double g) { return g; }, 0.001);
    const Counted runs(edge);
    (void)tune::learn_minimize(runs, unit_box());
    CHECK(none_twice(runs));
  }
  // A kink, |g - 0.3|, in batches of 3.
  {
    const Shape kink([](double g) { return std::fabs(g - 0.3); }, 2.0);
    const Counted runs(kink);
    tune::LearnOptions o = unit_box();
    o.batch = 3;
    const tune::LearnResult r = tune::learn_minimize(runs, o);
    CHECK(r.best.objective <= 1.01);
    CHECK(none_twice(runs));
  }
}

// The arm through tune(): the task, against the dense reference.
void tunes_the_arm() {
  tune::TuneRequest r;
  r.task.theta_ref_rad = 8 * M_PI / 180;
  r.task.payload_mass_kg = 0.3;
  r.task.gains.kp_V_per_rad = 750;
  r.task.gains.kd_V_s_per_rad = 150;
  r.strategy = tune::Strategy::learn;
  const tune::TuneSummary s = tune::tune(r);
  const tune::OracleObjective oracle(r.arm, r.task, {"kvc"}, r.law, r.simulation_options());
  double kvc_star = 0;
  const double c_star = flextune_test::dense_kvc_optimum(oracle, &kvc_star);
  CHECK(s.feasible);
  CHECK(s.objective_oracle <= 1.01 * c_star);
  CHECK(s.oracle_evaluations <= 30 + 1);
  CHECK(s.learn.has_value());
  CHECK(s.stages.size() == 1 && s.stages[0].stage == tune::Stage::learning_loop);
  // Every run of the loop, and the one that observes every metric for the report.
  CHECK(s.stages[0].evaluations + 1 == s.oracle_evaluations);
  CHECK(s.to_json()["strategy"] == "learn");
  CHECK(s.to_json()["learn"]["stop"] == std::string(tune::learn_stop_name(s.learn->stop)));
  CHECK(s.to_json()["learn"]["model"] == "committee");
  tune::TuneRequest with_kriging = r;
  with_kriging.learn_model = tune::LearnModel::kriging;
  const tune::TuneSummary k = tune::tune(with_kriging);
  CHECK(k.feasible);
  CHECK(k.objective_oracle <= 1.01 * c_star);
  CHECK(k.to_json()["learn"]["model"] == "kriging");
  CHECK(k.learn->stop == tune::LearnStop::converged);
  tune::TuneRequest bad = r;
  bad.optimizer = tune::Optimizer::bobyqa;
  CHECK_THROWS_WITH(tune::tune(bad), "the learn strategy chooses its points itself");
  bad = r;
  bad.learn_batch = 65;
  CHECK_THROWS_WITH(tune::tune(bad), "learn_batch = 65");
}

// Kriging as the loop's model (LearnOptions::model): the interior minimum, the cliff and
// the requirement as the committee meets them, nothing asked twice, the same path from the
// same seed, and the arm within 1 % of its dense optimum through tune().
void kriging_learns() {
  tune::LearnOptions o = unit_box();
  o.model = tune::LearnModel::kriging;
  {
    const Bowl bowl(0.3, 2.0, false);
    const Counted runs(bowl);
    const tune::LearnResult r = tune::learn_minimize(runs, o);
    CHECK(r.best.feasible);
    CHECK(r.best.objective <= 1.001);
    CHECK(r.stop == tune::LearnStop::converged);
    CHECK(none_twice(runs));
    // Measured: 5 runs, |g − 0.3| = 0.0066 (the committee: 6 runs, 0.011; J within the
    // tolerance 1e-3 needs 0.032): kriging's mean is exact at the runs, so its trust-region
    // step lands closer. A sixth run, to 0.0014, while a step promising less than 0.2 of the
    // tolerance still followed a gaining one (learn.cpp, kContinuationFraction).
    CHECK(r.best.evaluations <= 5);
    CHECK_NEAR(r.best.x[0], 0.3, 0, 0.008);
    const Counted again(bowl);
    (void)tune::learn_minimize(again, o);
    CHECK(again.asked() == runs.asked());
  }
  {
    const Bowl bowl(0.8, 0.55, false);
    const tune::LearnResult r = tune::learn_minimize(bowl, o);
    CHECK(r.best.feasible);
    CHECK(r.best.x[0] <= 0.55);
    CHECK_NEAR(r.best.x[0], 0.55, 0, 0.02);
    CHECK(r.stop != tune::LearnStop::budget);
  }
  {
    const Bowl bowl(0.3, 2.0, true);
    tune::LearnOptions with = o;
    with.requirement_bounds = {0.2};
    const tune::LearnResult r = tune::learn_minimize(bowl, with);
    CHECK(r.best.feasible);
    CHECK(r.best.x[0] <= 0.2);
    CHECK_NEAR(r.best.x[0], 0.2, 0, 0.02);
  }
  tune::LearnOptions bad = o;
  bad.kriging.nugget = 2;
  CHECK_THROWS_WITH(tune::learn_minimize(Bowl(0.3, 2.0, false), bad), "kriging nugget = 2");
  CHECK(tune::learn_model_from_name("kriging") == tune::LearnModel::kriging);
  CHECK_THROWS_WITH(tune::learn_model_from_name("gp"),
                    "unknown learn model 'gp' (expected committee, kriging)");
}

// A problem of benchmarks/tune_requirements.cpp: Kp ∈ [300, 800], Kd ∈ [100, 400], Kvc ∈
// [0, 1e6] tuned with learn and kriging under settling, overshoot and peak-command bounds.
tune::TuneRequest requirements_problem(double theta_ref_rad, double payload_kg,
                                       sim::Metric objective, double settling_s,
                                       double overshoot_percent, double peak_command_V) {
  tune::TuneRequest r;
  r.task.theta_ref_rad = theta_ref_rad;
  r.task.payload_mass_kg = payload_kg;
  r.gains = {"kp", "kd", "kvc"};
  r.lower = {300, 100, 0};
  r.upper = {800, 400, 1e6};
  r.objective = {{objective, 1.0}};
  r.requirements = {{"settling_time_s", settling_s},
                    {"overshoot_percent", overshoot_percent},
                    {"peak_abs_command_V", peak_command_V}};
  r.strategy = tune::Strategy::learn;
  r.learn_model = tune::LearnModel::kriging;
  return r;
}

// Kriging on three gains under requirements, the arm's problem on which a trust-region step
// that promised less than nothing (its centre inside the 1e-3 aim of a bound) but followed
// a gaining step found the optimum (tune_requirements seed 9, problem 6): J within 1 % of
// the reference J* = 2.5031e-5, the better of penalised DIRECT-L and ISRES with 5 319
// oracle runs, polished by COBYLA under the constraints (gains 300, 187.9, 436 890).
// Measured: 19 runs, J 0.027 % above J* (before the settling excess, 22 runs and 0.049 %;
// without that step 15 runs, 8.9 % above).
void kriging_meets_requirements_on_the_arm() {
  const tune::TuneRequest r =
      requirements_problem(0.3999183525839424, 0.32958668578599276, sim::Metric::criterion,
                           2.6484206308503544, 3.7704604071753574, 232.86114498986302);
  // The settling requirement's bound reaches the oracle, which measures its continuous
  // excess for the loop (without it: 22 runs here, 0.049 % above the reference).
  CHECK(r.simulation_options().settling_bound_s == 2.6484206308503544);
  const tune::TuneSummary s = tune::tune(r);
  std::printf(
      "three gains, tune_requirements seed 9 problem 6: %ld oracle evaluations, %.3g %% "
      "above the reference\n",
      s.oracle_evaluations, 100 * (s.objective_oracle / 2.5031176655473603e-05 - 1));
  CHECK(s.feasible);
  CHECK(s.objective_oracle <= 1.01 * 2.5031176655473603e-05);
  CHECK(s.oracle_evaluations <= 19 + 1);
  // A bound no run can meet (negative) has no excess to measure: the key stays without one.
  tune::TuneRequest never = r;
  never.requirements[0].upper_bound = -1;
  CHECK(std::isnan(never.simulation_options().settling_bound_s));
  // −0 and 0 are one bound, one archive key.
  never.requirements[0].upper_bound = -0.0;
  CHECK(!std::signbit(never.simulation_options().settling_bound_s));
}

// tune_requirements seed 9 problem 7 (ITAE under a settling bound at 1.03 s, the command
// bound active; its reference from 5 189 runs): kriging's steps aimed 1e-3 of the band
// inside the settling bound landed beyond it, and the region shrank to its minimum 17.4 %
// above J* after 32 runs; aimed 3e-3 inside (kKrigingOwnExcessMargin), 0.125 % in 33.
void kriging_settling_margin_on_the_arm() {
  const tune::TuneRequest r =
      requirements_problem(0.17421811833527118, 0.33945804506361216, sim::Metric::itae_error,
                           1.0265379811039639, 4.2037379505899395, 129.90332524150796);
  const tune::TuneSummary s = tune::tune(r);
  std::printf(
      "three gains, tune_requirements seed 9 problem 7: %ld oracle evaluations, %.3g %% "
      "above the reference\n",
      s.oracle_evaluations, 100 * (s.objective_oracle / 0.02292812562998805 - 1));
  CHECK(s.feasible);
  CHECK(s.objective_oracle <= 1.01 * 0.02292812562998805);
  CHECK(s.oracle_evaluations <= 33 + 1);
}

// Resume: a loop cut short (here by its budget, as a kill would cut it: every run it made
// is in the archive) and then run whole repeats none of those runs, and answers exactly as
// a whole run without an archive. The loop's path depends only on the runs' results and
// the seed, so the rerun asks for the same points and the archive answers them.
void resumes_from_the_archive() {
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() /
      ("flextune_test_learn_" + std::to_string(::getpid()) + ".ftarc");
  std::filesystem::remove(path);
  tune::TuneRequest r;
  r.task.theta_ref_rad = 12 * M_PI / 180;
  r.task.payload_mass_kg = 0.3;
  r.strategy = tune::Strategy::learn;
  const tune::TuneSummary whole = tune::tune(r);
  {
    archive::Archive a({path});
    tune::TuneRequest cut = r;
    cut.oracle_budget = 5;
    cut.archive = &a;
    const tune::TuneSummary first = tune::tune(cut);
    CHECK(first.oracle_runs == 5 + 1);  // and the metrics run
    CHECK(first.learn->stop == tune::LearnStop::budget);
  }
  archive::Archive a({path});
  tune::TuneRequest again = r;
  again.archive = &a;
  const tune::TuneSummary resumed = tune::tune(again);
  // The cut run's 5 loop runs, and its metrics run: the loop's 6th run did not beat its
  // best, so the report's all-metrics run is at the same gains (measured: 6 hits, 1 run).
  CHECK(resumed.archive_hits == 6);
  CHECK(resumed.oracle_runs + resumed.archive_hits == whole.oracle_evaluations);
  CHECK(resumed.gains == whole.gains);
  CHECK(resumed.objective_oracle == whole.objective_oracle);
  CHECK(resumed.learn->stop == whole.learn->stop);
  // Once more: everything is in the archive.
  const tune::TuneSummary third = tune::tune(again);
  CHECK(third.oracle_runs == 0);
  CHECK(third.gains == whole.gains);
  std::filesystem::remove(path);
  std::filesystem::remove(path.string() + ".lock");
}

}  // namespace

int main() {
  committee_interpolates_and_spreads();
  finds_interior_minimum();
  stops_at_the_cliff();
  meets_a_requirement();
  meets_a_grid_requirement();
  restores_feasibility();
  models_the_continuous_settling_excess();
  stops_at_a_zero_objective();
  own_excess_follows_its_requirement();
  budget_and_seed();
  batches();
  never_asks_twice();
  tunes_the_arm();
  kriging_learns();
  kriging_meets_requirements_on_the_arm();
  kriging_settling_margin_on_the_arm();
  resumes_from_the_archive();
  return flextune_test::report();
}
