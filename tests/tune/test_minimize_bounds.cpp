// The optimisers evaluate only inside the bounds, to the last bit: the network refuses
// a point outside its domain exactly (no tolerance), and bounds equal to the domain are
// allowed, so lower + s·(upper − lower) at s = 1 must not round above upper. With these
// bounds it does (a rounding tie: lower + (upper − lower) is one ulp above upper).
#include <flextune/tune/minimize.hpp>

#include "check.hpp"

#include <cmath>
#include <cstdio>
#include <mutex>
#include <string>
#include <vector>

using namespace flextune::tune;

class Recording final : public Objective {
 public:
  Recording() : Objective({"kvc"}) {}
  Evaluation evaluate(const double* g) const override {
    count();
    std::lock_guard<std::mutex> lock(mutex_);
    seen_.push_back(g[0]);
    return {std::exp(g[0]), {}, true, ""};
  }
  bool has_gradient() const override { return true; }
  Evaluation evaluate_with_gradient(const double* g, double* grad) const override {
    const Evaluation e = evaluate(g);
    grad[0] = e.objective;
    return e;
  }
  std::vector<double> seen() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return seen_;
  }

 private:
  mutable std::mutex mutex_;
  mutable std::vector<double> seen_;
};

int main() {
  const double lower = 0.13544378881983332, upper = 1.3161961886979576;
  // The premise: computed naively, the upper end lands outside.
  CHECK(lower + 1.0 * (upper - lower) > upper);
  for (const char* optimizer : {"grid", "direct-l", "bobyqa", "lbfgs", "ceres"}) {
    Recording f;
    MinimizeOptions o;
    o.optimizer = flextune::tune::parse_optimizer(optimizer);
    o.lower = {lower};
    o.upper = {upper};
    o.max_evaluations = std::string(optimizer) == "grid" ? 2 : 40;
    minimize(f, o);
    const std::vector<double> seen = f.seen();
    CHECK(!seen.empty());
    for (double g : seen) {
      if (!(g >= lower && g <= upper)) {
        CHECK(g >= lower && g <= upper);
        std::fprintf(stderr, "%s evaluated %.17g outside [%.17g, %.17g]\n", optimizer, g, lower,
                     upper);
      }
    }
    // The grid's ends are the bounds themselves.
    if (std::string(optimizer) == "grid") CHECK(seen.front() == lower && seen.back() == upper);
  }
  // A log coordinate whose span rounds to 0 (a range far below its offset) is the linear one,
  // as the search's own coordinates are: 0/0 made search_coordinate NaN there.
  MinimizeOptions tiny;
  tiny.lower = {0};
  tiny.upper = {5e-324};
  tiny.log_offset = {1e3};
  CHECK(flextune::tune::search_coordinate(tiny, 0, 5e-324) == 1.0);
  CHECK(flextune::tune::search_coordinate(tiny, 0, 0.0) == 0.0);
  return flextune_test::report();
}
