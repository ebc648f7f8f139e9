// Each optimiser on a known 1-D function with several local minima: the global ones
// find the global minimum, the local ones from a good start; an objective that is
// unstable everywhere gives "no stable gain", not a number; bad options throw.
#include <flextune/tune/minimize.hpp>
#include <flextune/tune/tune.hpp>

#include "check.hpp"

#include <cmath>
#include <cstdio>

using namespace flextune::tune;

// C(k) = exp(f(k)) with f having local minima near k = 0.2, 0.5, 0.8 (of [0, 1]); the
// global one at k* ≈ 0.5 (f(0.5) = −1), others at about −0.55. Gradient analytic.
class MultiModal final : public Objective {
 public:
  MultiModal() : Objective({"kvc"}) {}
  static double f(double k) {
    return 2.0 * (k - 0.5) * (k - 0.5) - std::cos(6 * 3.14159265358979323846 * (k - 0.5));
  }
  static double df(double k) {
    return 4.0 * (k - 0.5) +
           6 * 3.14159265358979323846 * std::sin(6 * 3.14159265358979323846 * (k - 0.5));
  }
  Evaluation evaluate(const double* g) const override {
    count();
    return {std::exp(f(g[0] / 1e6)), {}, true, ""};
  }
  bool has_gradient() const override { return true; }
  Evaluation evaluate_with_gradient(const double* g, double* grad) const override {
    count();
    const double c = std::exp(f(g[0] / 1e6));
    grad[0] = c * df(g[0] / 1e6) / 1e6;
    return {c, {}, true, ""};
  }
};

class AlwaysUnstable final : public Objective {
 public:
  AlwaysUnstable() : Objective({"kvc"}) {}
  Evaluation evaluate(const double*) const override {
    count();
    return {INFINITY, {}, false, "diverged"};
  }
};

// J = 2·max(0, 0.7 − k) on [0, 1] under the requirement "k" ≤ 0.8: zero and accepted on
// [0.7, 0.8], zero but violating above 0.8. Remembers the call that first met an accepted zero.
class ZeroAboveSeven final : public Objective {
 public:
  ZeroAboveSeven() : Objective({"kvc"}, {"k"}) {}
  Evaluation evaluate(const double* g) const override {
    count();
    Evaluation e{2 * std::max(0.0, 0.7 - g[0]), {g[0]}, true, ""};
    if (first_accepted_zero_ == 0 && e.objective == 0 && g[0] <= 0.8) {
      first_accepted_zero_ = evaluations();
    }
    return e;
  }
  long first_accepted_zero() const { return first_accepted_zero_; }

 private:
  mutable long first_accepted_zero_ = 0;
};

// An accepted J = 0 ends every NLopt method and Brent's at that run, as converged, and a zero
// that breaks the requirement does not (before: DIRECT-L, CRS2, MLSL and ISRES spent their
// budget of 200; BOBYQA, COBYLA and Brent ran on to 20, 11 and 17 calls). Through tune(), the
// oracle strategy skips its polish.
void stops_at_an_accepted_zero() {
  for (const char* name : {"direct-l", "crs2", "mlsl", "isres", "bobyqa", "cobyla", "brent"}) {
    const ZeroAboveSeven zero;
    MinimizeOptions o;
    o.optimizer = flextune::tune::parse_optimizer(name);
    o.lower = {0};
    o.upper = {1};
    o.requirement_bounds = {0.8};
    o.max_evaluations = 200;
    const MinimizeResult r = minimize(zero, o);
    std::printf("%-8s J = 0 first at call %ld of %ld, %s\n", name, zero.first_accepted_zero(),
                r.evaluations,
                std::string(flextune::tune::termination_name(r.termination)).c_str());
    CHECK(zero.first_accepted_zero() > 0);
    CHECK(r.evaluations == zero.first_accepted_zero());
    CHECK(r.termination == Termination::converged);
    CHECK(r.feasible && r.objective == 0 && r.x[0] >= 0.7 && r.x[0] <= 0.8);
  }
  const ZeroAboveSeven zero;
  TuneRequest t;
  t.custom_oracle = &zero;
  t.gains = {"kvc"};
  t.lower = {0};
  t.upper = {1};
  t.requirements = {{"k", 0.8}};
  t.strategy = Strategy::oracle;
  const TuneSummary s = tune(t);
  CHECK(s.feasible && s.objective_oracle == 0);
  CHECK(s.stages.size() == 1 && s.stages[0].termination == Termination::converged);
  CHECK(s.oracle_evaluations == zero.first_accepted_zero());
}

int main() {
  stops_at_an_accepted_zero();
  const MultiModal objective;
  for (const char* name : {"direct-l", "crs2", "mlsl", "grid"}) {
    MinimizeOptions o;
    o.optimizer = flextune::tune::parse_optimizer(name);
    o.lower = {0};
    o.upper = {1e6};
    o.max_evaluations = std::string(name) == "grid" ? 201 : 400;
    const MinimizeResult r = minimize(objective, o);
    std::printf("%-8s k = %.6f, %ld evaluations, %s\n", name, r.x[0] / 1e6, r.evaluations,
                std::string(flextune::tune::termination_name(r.termination)).c_str());
    CHECK(r.feasible);
    CHECK_NEAR(r.x[0] / 1e6, 0.5, 0, std::string(name) == "grid" ? 5e-3 : 2e-3);
    CHECK_NEAR(std::log(r.objective), -1.0, 0, 1e-3);
  }
  for (const char* name : {"bobyqa", "cobyla", "lbfgs", "ceres"}) {
    MinimizeOptions o;
    o.optimizer = flextune::tune::parse_optimizer(name);
    o.lower = {0};
    o.upper = {1e6};
    o.start = {0.45e6};  // inside the global basin (its neighbours are at 0.2 and 0.8)
    o.max_evaluations = 200;
    o.x_tolerance = 1e-7;
    const MinimizeResult r = minimize(objective, o);
    std::printf("%-8s k = %.6f, %ld evaluations, %s\n", name, r.x[0] / 1e6, r.evaluations,
                std::string(flextune::tune::termination_name(r.termination)).c_str());
    CHECK(r.feasible);
    CHECK_NEAR(r.x[0] / 1e6, 0.5, 0, 1e-4);
  }

  // The budget is a promise: never more objective calls than max_evaluations, for every
  // NLopt method (DIRECT-L ran 2 for a budget of 1 before the callback enforced it).
  for (const char* name : {"direct-l", "crs2", "mlsl", "isres", "bobyqa", "cobyla", "lbfgs"}) {
    for (const int budget : {1, 2, 7}) {
      MinimizeOptions b;
      b.optimizer = flextune::tune::parse_optimizer(name);
      b.lower = {0};
      b.upper = {1e6};
      b.max_evaluations = budget;
      const long before = objective.evaluations();
      const MinimizeResult r = minimize(objective, b);
      const long calls = objective.evaluations() - before;
      if (calls > budget || r.evaluations > budget) {
        std::printf("%s, budget %d: %ld calls, %ld reported\n", name, budget, calls, r.evaluations);
      }
      CHECK(calls <= budget);
      CHECK(r.evaluations == calls);
    }
  }

  const AlwaysUnstable unstable;
  MinimizeOptions o;
  o.lower = {0};
  o.upper = {1e6};
  o.max_evaluations = 30;
  const MinimizeResult none = minimize(unstable, o);
  CHECK(!none.feasible);
  CHECK(std::isinf(none.objective));

  CHECK_THROWS_WITH(flextune::tune::parse_optimizer("newton"), "unknown optimizer 'newton'");
  o.optimizer = flextune::tune::parse_optimizer("lbfgs");
  CHECK_THROWS_WITH(minimize(unstable, o), "needs a gradient");
  o.optimizer = flextune::tune::parse_optimizer("bobyqa");
  o.lower = {1e6};
  o.upper = {0};
  CHECK_THROWS_WITH(minimize(objective, o), "invalid bounds");
  o.lower = {NAN};
  CHECK_THROWS_WITH(minimize(objective, o), "invalid bounds");
  return flextune_test::report();
}
