// surrogate-then-oracle's refinement on the oracle around the surrogate's proposal — a part
// of tune(), in its own file because it is the one piece with a model-management loop.
// Not an API of its own: tune() is.
//
// With requirements, the refinement opens with corrected-surrogate steps (zeroth-order
// model management, as Dakota's surrogate-based local method without its trust region):
// the network scaled (J) and shifted (each requirement value) to agree with the oracle at
// the last point is re-optimised by COBYLA under the requirements in the local box, and
// the oracle evaluates that optimum. A step costs one oracle run and moves to where the
// corrected network says the constrained optimum is — on the problems of
// benchmarks/tune_requirements it reaches the active constraints in 1–3 runs, where COBYLA
// on the oracle alone spends its first n + 1 runs building a linear model. Then the local
// method (COBYLA with requirements, BOBYQA without) runs on the oracle in rounds with what
// is left of the budget: a round that ends on its box's edge (not the request's bound)
// re-centres the next one there.
#pragma once

#include <flextune/tune/tune.hpp>

#include <vector>

namespace flextune::tune {

/// The surrogate made to agree with the oracle at one point (zeroth-order model
/// management): J scaled by J_oracle/J_surrogate there, each requirement value shifted by
/// r_oracle − r_surrogate there. Used by the refinement and by robust tuning (per sample).
class CorrectedSurrogate final : public Objective {
 public:
  CorrectedSurrogate(const Objective& surrogate, double scale, std::vector<double> shift)
      : Objective(surrogate.gain_names(), surrogate.requirement_names()),
        surrogate_(surrogate),
        scale_(scale),
        shift_(std::move(shift)) {}
  Evaluation evaluate(const double* gains) const override {
    count();
    Evaluation e = surrogate_.evaluate(gains);
    e.objective *= scale_;
    for (std::size_t j = 0; j < shift_.size(); ++j) e.requirement_values[j] += shift_[j];
    return e;
  }

 private:
  const Objective& surrogate_;
  double scale_;
  std::vector<double> shift_;
};

/// The search options every stage of a request shares: its bounds, x tolerance,
/// requirement bounds and penalty, and Kvc in its logarithmic coordinate.
MinimizeOptions base_search_options(const TuneRequest& request);

/// An oracle evaluation as a search result (violation measured as minimize() does).
MinimizeResult as_result(const std::vector<double>& x, const Evaluation& e,
                         const std::vector<double>& bounds);

/// What the refinement needs: the request's search options (bounds, requirement bounds,
/// coordinates), the local method and the half-width of the local box as a fraction of
/// each gain's range.
struct RefinementSetting {
  MinimizeOptions base;
  Optimizer local_method = Optimizer::cobyla;
  double half_width = 0.1;
  int corrections = 8;  ///< at most this many corrected-surrogate steps (with requirements)
  int budget = 24;      ///< oracle runs in all
};

/// Refines `start` (the oracle's evaluation `at_start` of the proposal) on the oracle and
/// returns the best result seen (start itself if nothing better was found); appends what
/// ran to `stages`.
MinimizeResult refine_on_oracle(const Objective& surrogate, const Objective& oracle,
                                const RefinementSetting& setting, const MinimizeResult& start,
                                const Evaluation& at_start, std::vector<StageReport>& stages);

}  // namespace flextune::tune
