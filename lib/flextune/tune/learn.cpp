#include <flextune/data/design.hpp>
#include <flextune/tune/learn.hpp>
#include <flextune/util/joined.hpp>
#include <flextune/util/named.hpp>
#include <flextune/util/number_text.hpp>

#include <nlopt.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

namespace flextune::tune {

namespace {

constexpr util::Named<LearnStop> kStops[] = {
    {LearnStop::converged, "converged",
     "the model of the runs expects no step to improve the objective by the tolerance"},
    {LearnStop::radius, "trust-region-minimum", "the trust region fell below its minimum"},
    {LearnStop::no_progress, "no-progress",
     "several trust-region steps in a row did not improve the objective by the tolerance"},
    {LearnStop::budget, "budget", "the oracle budget was spent"},
    {LearnStop::zero_objective, "zero-objective",
     "a run met every requirement with J = 0 (at most 1e-300), which no run can improve"},
};

constexpr util::Named<LearnModel> kModels[] = {
    {LearnModel::committee, "committee", "an anchored committee of small networks"},
    {LearnModel::kriging, "kriging", "ordinary kriging (a Gaussian process, Matern 5/2)"},
};

constexpr double kInf = std::numeric_limits<double>::infinity();
/// The committee's spread is floored here (log J): an exact observation has spread ~0,
/// and EI's z must stay finite.
constexpr double kMinSpread = 1e-9;
/// Two points closer than this in the unit cube (per coordinate) are one point: the loop
/// never asks the oracle for a point it has run (nothing is evaluated twice).
constexpr double kSamePoint = 1e-9;
/// The global step keeps this far (max-norm, unit cube) from every run.
constexpr double kExplorationGap = 0.02;
/// The penalty per unit of predicted relative violation in the trust-region step (the
/// exact penalty of minimize(), MinimizeOptions::violation_penalty).
constexpr double kViolationPenalty = 3.0;
/// The trust-region step aims this far (relative excess) inside each requirement's bound.
/// A step aimed at the bound itself landed a grid step of the settling time beyond it
/// (excess 4e-4), failed the ratio test and shrank the region to its minimum 3-4 % short of
/// J* (tune_requirements seed 9, kriging). Chosen on seed 13's problems (0 / 1e-3 / 3e-3 /
/// 1e-2: kriging 11 / 11 / 10 / 9 of 12 within 1 %; the committee 6 / 8 of 12 for 0 / 1e-3).
constexpr double kRequirementMargin = 1e-3;
/// The same with kriging for a requirement whose excess the objective measures itself: the
/// oracle's settling requirement, with its continuous excess (in the band's units: 3e-3 aims the
/// largest error after the bound 0.3 % inside the band): a step aimed 1e-3 inside landed beyond it
/// often enough to shrink the region at a kink of the excess short of J*. Chosen on
/// tune_requirements seeds 9, 13, 17, 21 and 23 (60 problems): 1e-3 / 3e-3 / 1e-2: 50 / 54 / 51
/// within 1 % of J*, 5 / 2 / 5 infeasible, 38.8 / 37.1 / 38.7 runs mean (2e-2, 3e-2, 0.1 on seeds
/// 9, 13, 17: 28, 30, 26 of 36 within 1 %, against 34 for 3e-3). The committee keeps
/// kRequirementMargin: with 3e-3 on seeds 9, 13, 17 it had 22 of 36 within 1 %, 2 infeasible, 46.9
/// runs, against 23, 0, 44.4 (docs/tuning.md).
constexpr double kKrigingOwnExcessMargin = 3e-3;
/// Kriging's continuation after a gaining trust-region step, on a problem without
/// requirements, only when the step promises this fraction of the tolerance. On the arm's
/// one gain the continuations promised 1e-8 to 1e-4 and 99 of 101 gained less than the
/// tolerance (learn_loop seeds 11, 13, 14, 31-33); with requirements the promise is the
/// aim 1e-3 inside a bound, not a gain, and a step promising less than nothing found the
/// optimum 8.9 % below (tune_requirements seed 9, problem 6), so they continue as before.
/// Chosen among 0 (continue always) / 0.01 / 0.1 / 0.2 / 0.3 / 0.5 / 1 (never) on those
/// seeds: runs spent 7.42 / 7.15 / 6.97 / 6.90 / 6.86 / 6.83 / 6.80 mean, 144 of 144 within
/// 1 % each; Branin seeds 1001-1030 (0 / 0.1 / 0.2 / 0.3 / 0.5 / 1): 30 / 30 / 30 / 29 / 29 /
/// 29 of 30; Hartmann-6 1001-1010 (0, 0.1, 0.2): 8 of 10 in 90.5 each. The largest that kept
/// Branin.
constexpr double kContinuationFraction = 0.2;

double normal_cdf(double z) {
  return 0.5 * std::erfc(-z / std::sqrt(2.0));
}
double normal_pdf(double z) {
  return std::exp(-0.5 * z * z) / std::sqrt(2.0 * M_PI);
}

// The loop's model of one quantity on the runs: the anchored committee (its members'
// spread the uncertainty) or kriging (its standard error), by LearnOptions::model.
class Model {
 public:
  struct Prediction {
    double mean = 0, std = 0;
  };
  void fit(const Eigen::MatrixXd& X, const Eigen::VectorXd& y, const LearnOptions& o,
           unsigned long long seed) {
    if (o.model == LearnModel::kriging) {
      kriging_.fit(X, y, o.kriging, o.warm_start);
      return;
    }
    surrogate::AnchoredCommitteeOptions c = o.committee;
    c.seed = seed;
    committee_.fit(X, y, std::vector<bool>(static_cast<std::size_t>(y.size()), false), c,
                   o.warm_start);
  }
  bool fitted() const { return committee_.fitted() || kriging_.fitted(); }
  Prediction predict(const double* x) const {
    if (!fitted()) throw std::logic_error("learn: a model asked for a prediction before its fit");
    if (kriging_.fitted()) {
      const auto p = kriging_.predict(x);
      return {p.mean, p.std};
    }
    const auto p = committee_.predict(x);
    return {p.mean, p.std};
  }

 private:
  surrogate::AnchoredCommittee committee_;
  surrogate::Kriging kriging_;
};

// Everything the loop learns from the runs, fitted together (and refitted with the liars).
struct Models {
  Model f;                 ///< log J on the settled runs
  std::vector<Model> req;  ///< each requirement's relative excess on the settled runs
  Model settling;          ///< +1 settled, −1 not (once a run has not settled)
};

struct Run {
  std::vector<double> s;  ///< unit cube
  Evaluation e;
  bool settled = false;        ///< feasible with a finite J
  double f = 0;                ///< log J (settled only)
  std::vector<double> excess;  ///< per requirement (settled only)
  bool accepted = false;       ///< settled and every requirement holds
  double violation = kInf;     ///< Σ max(0, excess) (settled only)
};

class Loop {
 public:
  Loop(const Objective& objective, const LearnOptions& o)
      : objective_(objective),
        o_(o),
        n_(objective.dimension()),
        m_(o.requirement_bounds.size()),
        coordinates_(o.lower, o.upper, o.log_offset),
        radius_(o.initial_radius) {
    models_.req.resize(m_);
  }

  LearnResult run() {
    LearnResult result;
    result.initial_points =
        std::min(o_.initial_points > 0 ? o_.initial_points : initial_design_size(n_), o_.budget);
    evaluate(latin_hypercube(result.initial_points));
    report_progress();
    int without_progress = 0;
    bool improved_last = false;  // the last batch improved the best by the tolerance
    bool restored_last = false;  // the last iteration was a restoring step
    while (true) {
      // J = 0 is the least any run can reach (measured without this check: with J = 0 from
      // the second run on, the committee spent 21 runs and kriging its budget of 30).
      if (best_f() <= std::log(kSmallestObjective)) {  // f = log max(J, kSmallestObjective)
        result.stop = LearnStop::zero_objective;
        break;
      }
      if (spent() >= static_cast<std::size_t>(o_.budget)) {
        result.stop = LearnStop::budget;
        break;
      }
      ++result.iterations;
      fit(models_, runs_);
      const double before = best_f();
      const int local_before = result.local_steps;
      std::vector<std::vector<double>> batch;
      const std::size_t q =
          std::min<std::size_t>(static_cast<std::size_t>(o_.batch), o_.budget - spent());
      const bool had_accepted = best_index() >= 0;
      // No accepted run yet, but a settled one: every other iteration a restoring step, the
      // trust region's step around the least violating run on the merit log J + penalty ×
      // violation, between the global steps that maximise the probability of feasibility.
      // The probability alone draws the loop to the cube's corners, where the models are
      // least sure; restoring steps alone crawl and never look elsewhere. Chosen on the
      // requirement problems of tune_requirements seeds 9 and 13, both models, against the
      // probability alone and restoring at every iteration (docs/tuning.md).
      bool restoring = false;
      if (!had_accepted && !restored_last && least_violating_index() >= 0 &&
          radius_ >= o_.min_radius) {
        const Step step = trust_region_step(least_violating_index());
        if (step.predicted >= o_.improvement_tolerance && !known(step.s)) {
          batch.push_back(step.s);
          pending_step_ = step;
          ++result.restoring_steps;
          restoring = true;
        }
      }
      restored_last = restoring;
      if (restoring) {
        // the step is in the batch
      } else if (!had_accepted) {
        // No accepted run: look where the requirements (and settling) most likely hold; where
        // that is a run already made (the probability is 0 everywhere the committees have
        // seen, and DIRECT-L keeps its first point), in the largest hole of the cube instead.
        std::vector<double> s = maximise(models_, Acquisition::feasibility);
        if (known(s)) s = farthest_point();
        batch.push_back(std::move(s));
        ++result.global_steps;
      } else {
        const std::vector<double> s_ei = maximise(models_, Acquisition::improvement);
        const double ei = acquisition(models_, s_ei.data(), Acquisition::improvement);
        result.last_expected_improvement = ei;
        if (ei >= o_.improvement_tolerance && !known(s_ei)) {
          batch.push_back(s_ei);
          ++result.global_steps;
        } else {
          const Step step = trust_region_step(best_index());
          if (step.predicted < o_.improvement_tolerance) {
            // The model sees no better point near the best run. The committee is believed
            // if its members agree across the whole region, else the point where they
            // disagree most is run (a probe, which teaches them most about the region);
            // kriging, whose error is honest next to runs too, if its expected improvement
            // anywhere in the region is below the tolerance, else that point is run.
            const bool kriging = o_.model == LearnModel::kriging;
            const Probe probe = kriging ? best_local_improvement() : widest_spread();
            const bool believed = probe.spread < o_.improvement_tolerance || known(probe.s);
            if (believed && kriging && improved_last && !known(step.s) &&
                (m_ > 0 || step.predicted >= kContinuationFraction * o_.improvement_tolerance)) {
              // Kriging's mean between runs close together can promise too little right
              // after a step that gained more than it promised: the step is taken anyway
              // while steps keep gaining (without requirements, when it promises at least
              // kContinuationFraction of the tolerance).
              batch.push_back(step.s);
              pending_step_ = step;
              ++result.local_steps;
            } else if (believed) {
              result.stop = LearnStop::converged;
              break;
            } else {
              batch.push_back(probe.s);
              ++result.local_steps;
            }
          } else if (known(step.s)) {
            // The model's best in the region is a run already made: only a smaller region
            // can tell more.
            radius_ *= 0.25;
          } else {
            batch.push_back(step.s);
            pending_step_ = step;
            ++result.local_steps;
          }
          if (radius_ < o_.min_radius) {
            result.stop = LearnStop::radius;
            break;
          }
        }
      }
      fill_with_liars(batch, q);
      if (!batch.empty()) {
        evaluate(batch);
        report_progress();
      }
      update_radius();
      // The restoring steps' region says nothing of the accepted run's neighbourhood.
      if (!had_accepted && best_index() >= 0) radius_ = o_.initial_radius;
      // Soft convergence counts the local steps that fail; a global step that finds
      // nothing has still taught the committee about a region (near a cliff, most do), and
      // a restoring step cannot improve a best that does not exist yet.
      const bool local = result.local_steps > local_before;
      improved_last = best_f() < before - o_.improvement_tolerance;
      if (improved_last) {
        without_progress = 0;
      } else if (local) {
        ++without_progress;
      }
      if (without_progress >= o_.patience) {
        result.stop = LearnStop::no_progress;
        break;
      }
    }
    result.radius = radius_;
    result.best = best_result();
    result.best_after = best_after_;
    return result;
  }

 private:
  /// improvement: EI away from the runs (the global step); local_improvement: EI anywhere
  /// (kriging's probe in the trust region); feasibility: the probability alone.
  enum class Acquisition { improvement, local_improvement, feasibility };

  struct Step {
    std::vector<double> s;
    double predicted = 0;  ///< predicted decrease of f from the centre
    double centre_f = 0;
    bool on_edge = false;  ///< s on the trust region's boundary
    bool valid = false;
    bool centre_accepted = true;
  };

  std::size_t spent() const { return runs_.size(); }

  void report_progress() const {
    if (o_.progress) o_.progress(static_cast<int>(spent()), o_.budget);
  }

  // The trust region around run c, within the unit cube.
  void region(const Run& c, std::vector<double>& lo, std::vector<double>& hi) const {
    lo.resize(n_);
    hi.resize(n_);
    for (std::size_t i = 0; i < n_; ++i) {
      lo[i] = std::max(0.0, c.s[i] - radius_);
      hi[i] = std::min(1.0, c.s[i] + radius_);
    }
  }

  // DIRECT-L's evaluations per gain when it maximises the acquisition. Kriging's expected
  // improvement is a landscape of narrow peaks between runs (short length-scales): 1000
  // per gain, chosen on Branin seeds 1001-1030 (300: 30/30 within 1 % in 25.7 evaluations
  // mean, 1000: 30/30 in 24.4, 3000: 29/30, nugget 1e-8); on the arm the choice changes
  // nothing measurable (learn_loop seeds 11, 13, 14, 31-33). The committee's 300 is as it
  // was chosen.
  int direct_evaluations_per_gain() const { return o_.model == LearnModel::kriging ? 1000 : 300; }

  // data::unit_design's Latin hypercube (the best of several by maximin) from the seed: the
  // same points on every platform, where <random>'s distributions and std::shuffle are
  // left to the standard library.
  std::vector<std::vector<double>> latin_hypercube(int points) const {
    return data::unit_design(data::DesignKind::lhs, static_cast<std::size_t>(points), n_, o_.seed);
  }

  void evaluate(const std::vector<std::vector<double>>& batch) {
    std::vector<std::vector<double>> gains;
    for (const auto& s : batch) gains.push_back(coordinates_.to_gains(s.data()));
    const std::vector<Evaluation> got = objective_.evaluate_all(gains);
    if (got.size() != batch.size()) {
      throw std::logic_error("the objective's evaluate_all returned " + std::to_string(got.size()) +
                             " evaluations for " + std::to_string(batch.size()) + " points");
    }
    for (std::size_t k = 0; k < batch.size(); ++k) {
      Run r;
      r.s = batch[k];
      r.e = got[k];
      r.settled = r.e.feasible && is_valid_objective(r.e.objective);
      if (r.settled) {
        if (r.e.requirement_values.size() != m_) {
          throw std::logic_error("the objective returned " +
                                 std::to_string(r.e.requirement_values.size()) +
                                 " requirement values for " + std::to_string(m_) + " bounds");
        }
        if (!r.e.requirement_excess.empty() && r.e.requirement_excess.size() != m_) {
          throw std::logic_error("the objective returned " +
                                 std::to_string(r.e.requirement_excess.size()) +
                                 " own requirement excesses for " + std::to_string(m_) +
                                 " requirements (one each, or none)");
        }
        r.f = std::log(std::max(r.e.objective, kSmallestObjective));
        r.violation = 0;
        for (std::size_t j = 0; j < m_; ++j) {
          r.excess.push_back(excess_of(r.e, j));
          r.violation += std::max(0.0, r.excess.back());
        }
        r.accepted = r.violation == 0;
      }
      runs_.push_back(std::move(r));
      best_after_.push_back(
          best_index() < 0 ? kInf : runs_[static_cast<std::size_t>(best_index())].e.objective);
    }
  }

  // Requirement j's excess, ≤ 0 where it holds: the objective's own where it has one (the
  // oracle's settling-bound excess: docs/tuning.md, "The settling requirement as a
  // continuous excess"), else the relative excess (v − b)/|b|; within ±kMaxRequirementExcess
  // (above as requirement_excess() caps; below so that a value of −∞ is still a number the
  // models can fit: a requirement held by ten times its bound is held). minimize()'s methods
  // read the relative excess alone: the own excess measured no better there (docs/tuning.md).
  double excess_of(const Evaluation& e, std::size_t j) {
    const double relative =
        std::max(requirement_excess(e.requirement_values[j], o_.requirement_bounds[j]),
                 -kMaxRequirementExcess);
    if (j >= e.requirement_excess.size() || std::isnan(e.requirement_excess[j])) return relative;
    const double own = e.requirement_excess[j];
    if ((relative > 0) != (own > 0)) {
      throw std::logic_error("requirement " + objective_.requirement_names()[j] +
                             ": the objective's own excess " + util::number_text(own) +
                             " disagrees with its value " +
                             util::number_text(e.requirement_values[j]) + " against the bound " +
                             util::number_text(o_.requirement_bounds[j]) +
                             " (an excess of the wrong sign, or measured for another bound)");
    }
    own_excess_[j] = true;
    return std::clamp(own, -kMaxRequirementExcess, kMaxRequirementExcess);
  }

  // What a trust-region step is judged by: log J plus the penalty on the violation (log J
  // alone for an accepted run); +∞ for a run that did not settle.
  static double merit(const Run& r) {
    return r.settled ? r.f + kViolationPenalty * r.violation : kInf;
  }

  int least_violating_index() const {
    int pick = -1;
    double least = kInf;
    for (std::size_t k = 0; k < runs_.size(); ++k) {
      if (runs_[k].settled && runs_[k].violation < least) {
        least = runs_[k].violation;
        pick = static_cast<int>(k);
      }
    }
    return pick;
  }

  // Of the runs that did not settle, the first by unsettled_rank (minimize()'s order).
  int best_unsettled_index() const {
    int pick = -1;
    for (std::size_t k = 0; k < runs_.size(); ++k) {
      if (pick < 0 ||
          unsettled_rank(runs_[k].e) < unsettled_rank(runs_[static_cast<std::size_t>(pick)].e)) {
        pick = static_cast<int>(k);
      }
    }
    return pick;
  }

  int best_index() const {
    int best = -1;
    for (std::size_t k = 0; k < runs_.size(); ++k) {
      if (runs_[k].accepted && (best < 0 || runs_[k].f < runs_[static_cast<std::size_t>(best)].f)) {
        best = static_cast<int>(k);
      }
    }
    return best;
  }
  double best_f() const {
    const int b = best_index();
    return b < 0 ? kInf : runs_[static_cast<std::size_t>(b)].f;
  }

  bool near_a_run(const double* s) const {
    for (const Run& r : runs_) {
      double d = 0;
      for (std::size_t i = 0; i < n_; ++i) d = std::max(d, std::fabs(r.s[i] - s[i]));
      if (d < kExplorationGap) return true;
    }
    return false;
  }

  // One point: within kSamePoint in the cube, or the same gains (in a range a few ulps
  // wide, distinct cube points round to one gain: the loop ran such a point twice).
  bool same_point(const std::vector<double>& a, const std::vector<double>& b) const {
    bool close = true;
    for (std::size_t i = 0; i < a.size(); ++i)
      close = close && std::fabs(a[i] - b[i]) <= kSamePoint;
    return close || coordinates_.to_gains(a.data()) == coordinates_.to_gains(b.data());
  }
  bool known(const std::vector<double>& s) const {
    return std::any_of(runs_.begin(), runs_.end(),
                       [&](const Run& r) { return same_point(r.s, s); });
  }

  // The models on the runs (and the liars among them).
  void fit(Models& models, const std::vector<Run>& runs) {
    const auto X = inputs(runs);
    double worst = -kInf;
    for (const Run& r : runs) {
      if (r.settled) worst = std::max(worst, r.f);
    }
    const Eigen::Index count = static_cast<Eigen::Index>(runs.size());
    if (!std::isfinite(worst)) return;  // nothing settled: nothing to learn a J from
    std::vector<std::size_t> settled;
    for (std::size_t k = 0; k < runs.size(); ++k) {
      if (runs[k].settled) settled.push_back(k);
    }
    // Settling as a constraint of its own: +1 settled, −1 not, fitted as a regression (the
    // boundary is where the committee's mean crosses 0), only once a run has not settled.
    if (settled.size() < runs.size()) {
      Eigen::VectorXd label(count);
      for (Eigen::Index k = 0; k < count; ++k)
        label(k) = runs[static_cast<std::size_t>(k)].settled ? 1.0 : -1.0;
      models.settling.fit(X, label, o_, o_.committee.seed + 104729);
    }
    // J and the requirements' excesses on the settled runs alone.
    Eigen::MatrixXd Xs(static_cast<Eigen::Index>(n_), static_cast<Eigen::Index>(settled.size()));
    for (std::size_t k = 0; k < settled.size(); ++k)
      Xs.col(static_cast<Eigen::Index>(k)) = X.col(static_cast<Eigen::Index>(settled[k]));
    Eigen::VectorXd y(static_cast<Eigen::Index>(settled.size()));
    for (std::size_t k = 0; k < settled.size(); ++k)
      y(static_cast<Eigen::Index>(k)) = runs[settled[k]].f;
    models.f.fit(Xs, y, o_, o_.committee.seed);
    for (std::size_t j = 0; j < m_; ++j) {
      Eigen::VectorXd g(static_cast<Eigen::Index>(settled.size()));
      for (std::size_t k = 0; k < settled.size(); ++k)
        g(static_cast<Eigen::Index>(k)) = runs[settled[k]].excess[j];
      models.req[j].fit(Xs, g, o_, o_.committee.seed + 7919 * (j + 1));
    }
  }

  Eigen::MatrixXd inputs(const std::vector<Run>& runs) const {
    Eigen::MatrixXd X(static_cast<Eigen::Index>(n_), static_cast<Eigen::Index>(runs.size()));
    for (std::size_t k = 0; k < runs.size(); ++k) {
      for (std::size_t i = 0; i < n_; ++i) {
        X(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(k)) = 2 * runs[k].s[i] - 1;
      }
    }
    return X;
  }

  Model::Prediction predict(const Model& c, const double* s) const {
    double x[surrogate::kMaxLayerWidth];
    for (std::size_t i = 0; i < n_; ++i) x[i] = 2 * s[i] - 1;
    return c.predict(x);
  }

  // The probability that a run at s settles and meets every requirement.
  double feasibility(const Models& models, const double* s) const {
    double p = 1;
    if (models.settling.fitted()) {
      const auto g = predict(models.settling, s);
      p *= normal_cdf(g.mean / std::max(g.std, kMinSpread));
    }
    for (const auto& c : models.req) {
      if (!c.fitted()) return p;
      const auto g = predict(c, s);
      p *= normal_cdf(-g.mean / std::max(g.std, kMinSpread));
    }
    return p;
  }

  double acquisition(const Models& models, const double* s, Acquisition a) const {
    const double p = feasibility(models, s);
    if (a == Acquisition::feasibility || !models.f.fitted()) return p;
    // The global step explores: next to a run, refining is the trust region's work (the
    // committee's wiggles between close runs would otherwise draw steps of no value).
    if (a == Acquisition::improvement && near_a_run(s)) return 0;
    const auto y = predict(models.f, s);
    const double sd = std::max(y.std, kMinSpread);
    const double gap = best_f_for_ei_ - y.mean;
    const double z = gap / sd;
    return p * (gap * normal_cdf(z) + sd * normal_pdf(z));
  }

  // argmax of the acquisition over the unit cube: DIRECT-L, then BOBYQA from its best.
  std::vector<double> maximise(const Models& models, Acquisition a, std::vector<double> lo = {},
                               std::vector<double> hi = {}) {
    best_f_for_ei_ = best_f();
    if (a == Acquisition::feasibility && !models.f.fitted() &&
        (models.req.empty() || !models.req[0].fitted())) {
      return farthest_point();
    }
    struct Data {
      const Loop* loop;
      const Models* models;
      Acquisition a;
    } data{this, &models, a};
    const auto f = [](unsigned n, const double* s, double*, void* d) {
      (void)n;
      const Data& x = *static_cast<const Data*>(d);
      return -x.loop->acquisition(*x.models, s, x.a);
    };
    if (lo.empty()) lo.assign(n_, 0.0), hi.assign(n_, 1.0);
    std::vector<double> s(n_);
    for (std::size_t i = 0; i < n_; ++i) s[i] = 0.5 * (lo[i] + hi[i]);
    double value = 0;
    direct_l(f, &data, lo, hi, static_cast<int>(direct_evaluations_per_gain() * n_), s, value);
    polish(f, &data, s, lo, hi);
    return s;
  }

  // NLopt's DIRECT-L on f in [lo, hi]; x and value receive its best point. Its roundoff-
  // limited and forced stops are not failures here: they keep the best point found.
  static void direct_l(nlopt::func f, void* data, const std::vector<double>& lo,
                       const std::vector<double>& hi, int max_evaluations, std::vector<double>& x,
                       double& value) {
    nlopt::opt g(nlopt::GN_DIRECT_L, static_cast<unsigned>(x.size()));
    g.set_lower_bounds(lo);
    g.set_upper_bounds(hi);
    g.set_min_objective(f, data);
    g.set_maxeval(max_evaluations);
    try {
      g.optimize(x, value);
    } catch (const std::exception&) {
    }
  }

  static void polish(nlopt::func f, void* data, std::vector<double>& s,
                     const std::vector<double>& lo, const std::vector<double>& hi) {
    nlopt::opt l(nlopt::LN_BOBYQA, static_cast<unsigned>(s.size()));
    l.set_lower_bounds(lo);
    l.set_upper_bounds(hi);
    l.set_min_objective(f, data);
    l.set_maxeval(static_cast<int>(60 * s.size()));
    l.set_xtol_abs(1e-7);
    std::vector<double> step(s.size());
    for (std::size_t i = 0; i < s.size(); ++i) step[i] = std::max(1e-4, 0.05 * (hi[i] - lo[i]));
    l.set_initial_step(step);
    std::vector<double> t = s;
    double value = 0;
    try {
      l.optimize(t, value);
      s = t;
    } catch (const std::exception&) {
    }
  }

  // Nothing settled yet: the point of the cube farthest from every run (maximin), searched
  // by DIRECT-L.
  std::vector<double> farthest_point() const { return farthest_point(runs_); }
  std::vector<double> farthest_point(const std::vector<Run>& runs) const {
    const auto f = [](unsigned n, const double* s, double*, void* d) {
      const auto& runs = *static_cast<const std::vector<Run>*>(d);
      double nearest = kInf;
      for (const Run& r : runs) {
        double d2 = 0;
        for (unsigned i = 0; i < n; ++i) d2 += (r.s[i] - s[i]) * (r.s[i] - s[i]);
        nearest = std::min(nearest, d2);
      }
      return -nearest;
    };
    std::vector<double> s(n_, 0.5);
    double value = 0;
    direct_l(f, const_cast<std::vector<Run>*>(&runs), std::vector<double>(n_, 0.0),
             std::vector<double>(n_, 1.0), static_cast<int>(300 * n_), s, value);
    return s;
  }

  // The corrected model's minimum in the trust region around run `centre`: the best accepted
  // run, or before any is accepted the least violating one (a restoring step).
  Step trust_region_step(int centre) {
    const Run& c = runs_[static_cast<std::size_t>(centre)];
    Step step;
    step.centre_accepted = c.accepted;
    step.centre_f = merit(c);
    const double shift = c.f - predict(models_.f, c.s.data()).mean;
    std::vector<double> shifts(m_);
    for (std::size_t j = 0; j < m_; ++j) {
      shifts[j] = c.excess[j] - predict(models_.req[j], c.s.data()).mean;
    }
    struct Data {
      const Loop* loop;
      double shift;
      const std::vector<double>* shifts;
    } data{this, shift, &shifts};
    const auto f = [](unsigned, const double* s, double*, void* d) {
      const Data& x = *static_cast<const Data*>(d);
      return x.loop->corrected_merit(s, x.shift, *x.shifts);
    };
    std::vector<double> lo, hi;
    region(c, lo, hi);
    std::vector<double> s = c.s;
    double value = corrected_merit(s.data(), shift, shifts);
    {
      std::vector<double> t = s;
      double v = 0;
      direct_l(f, &data, lo, hi, static_cast<int>(200 * n_), t, v);
      if (v < value) s = t, value = v;
    }
    polish(f, &data, s, lo, hi);
    value = corrected_merit(s.data(), shift, shifts);
    step.s = s;
    step.predicted = step.centre_f - value;
    for (std::size_t i = 0; i < n_; ++i) {
      const bool inside_cube = s[i] > 0 && s[i] < 1;
      if (inside_cube && (s[i] <= lo[i] + 1e-6 || s[i] >= hi[i] - 1e-6)) step.on_edge = true;
    }
    step.valid = true;
    return step;
  }

  struct Probe {
    std::vector<double> s;
    double spread = 0;  ///< the committee's spread at s, or kriging's expected improvement
  };
  // Kriging's probe: the point of largest expected improvement in the trust region, next to
  // runs too (its standard error vanishes at a run, so EI there is honest).
  Probe best_local_improvement() {
    const Run& c = runs_[static_cast<std::size_t>(best_index())];
    std::vector<double> lo, hi;
    region(c, lo, hi);
    Probe p;
    p.s = maximise(models_, Acquisition::local_improvement, lo, hi);
    p.spread = acquisition(models_, p.s.data(), Acquisition::local_improvement);
    return p;
  }

  // The point of the trust region where the objective's committee disagrees most.
  Probe widest_spread() const {
    const Run& c = runs_[static_cast<std::size_t>(best_index())];
    std::vector<double> lo, hi;
    region(c, lo, hi);
    const auto f = [](unsigned, const double* s, double*, void* d) {
      const Loop& loop = *static_cast<const Loop*>(d);
      return -loop.predict(loop.models_.f, s).std;
    };
    Probe p;
    p.s = c.s;
    double v = 0;
    direct_l(f, const_cast<Loop*>(this), lo, hi, static_cast<int>(200 * n_), p.s, v);
    p.spread = predict(models_.f, p.s.data()).std;
    return p;
  }

  // How far inside requirement j's bound a trust-region step aims.
  double margin(std::size_t j) const {
    return o_.model == LearnModel::kriging && own_excess_[j] ? kKrigingOwnExcessMargin
                                                             : kRequirementMargin;
  }

  double corrected_merit(const double* s, double shift, const std::vector<double>& shifts) const {
    double v = predict(models_.f, s).mean + shift;
    // A point the settling committee puts beyond the cliff is no step.
    if (models_.settling.fitted() && predict(models_.settling, s).mean < 0) return kInf;
    for (std::size_t j = 0; j < m_; ++j) {
      v += kViolationPenalty *
           std::max(0.0, predict(models_.req[j], s).mean + shifts[j] + margin(j));
    }
    return v;
  }

  // Dakota's ratio test on the last trust-region step.
  void update_radius() {
    if (!pending_step_.valid) return;
    const Step step = std::exchange(pending_step_, Step{});
    // The step's point was the first of the batch just run (the liars come after it).
    const auto run =
        std::find_if(runs_.rbegin(), runs_.rend(), [&](const Run& x) { return x.s == step.s; });
    if (run == runs_.rend()) return;
    // From an accepted centre only an accepted run is progress; a restoring step's by merit.
    const double actual = step.centre_accepted ? (run->accepted ? step.centre_f - run->f : -kInf)
                                               : step.centre_f - merit(*run);
    const double ratio = step.predicted > 0 ? actual / step.predicted : -kInf;
    if (ratio < 0.25) {
      radius_ *= 0.25;
    } else if (ratio > 0.75 && step.on_edge) {
      radius_ = std::min(0.5, 2 * radius_);
    }
  }

  // q − 1 more points by the constant liar: each chosen point joins the data at the
  // committee's prediction, the committees are refitted, and the next maximiser is taken.
  void fill_with_liars(std::vector<std::vector<double>>& batch, std::size_t q) {
    if (batch.empty() || batch.size() >= q) return;
    std::vector<Run> with_lies = runs_;
    Models models = models_;
    while (batch.size() < q) {
      Run lie;
      lie.s = batch.back();
      // Before any run has settled there is nothing to predict: the lie is a run that did
      // not settle, and the next point the one farthest from every run and lie.
      lie.settled = models.f.fitted();
      if (lie.settled) {
        lie.f = predict(models.f, lie.s.data()).mean;
        for (std::size_t j = 0; j < m_; ++j) {
          lie.excess.push_back(predict(models.req[j], lie.s.data()).mean);
        }
      }
      with_lies.push_back(lie);
      fit(models, with_lies);
      // Not a run, nor a point of the batch (two maximisers a rounding error apart are one).
      const auto repeated = [&](const std::vector<double>& s) {
        bool r = known(s);
        for (const auto& b : batch) r = r || same_point(b, s);
        return r;
      };
      std::vector<double> s = !models.f.fitted() ? farthest_point(with_lies)
                              : best_index() < 0 ? maximise(models, Acquisition::feasibility)
                                                 : maximise(models, Acquisition::improvement);
      // The feasibility maximiser at a point already chosen: the largest hole instead, as
      // the loop's own feasibility step does (without it, a batch of q ran one point per
      // iteration until a run was accepted: the same runs as q = 1 in 2-3 times the time).
      if (best_index() < 0 && models.f.fitted() && repeated(s)) s = farthest_point(with_lies);
      if (repeated(s)) break;
      batch.push_back(std::move(s));
    }
  }

  MinimizeResult best_result() const {
    MinimizeResult r;
    r.evaluations = static_cast<long>(runs_.size());
    r.termination = Termination::converged;
    // The best accepted run, else the least-violating settled one, else the best unsettled
    // one (TuneSummary::feasible's promise).
    int pick = best_index();
    if (pick < 0) pick = least_violating_index();
    if (pick < 0) pick = best_unsettled_index();
    if (pick < 0) return r;  // no run at all
    const Run& b = runs_[static_cast<std::size_t>(pick)];
    r.x = coordinates_.to_gains(b.s.data());
    r.objective = b.settled ? b.e.objective : kInf;
    r.requirement_values = b.e.requirement_values;
    r.feasible = b.accepted;
    r.violation = b.settled ? b.violation : kInf;
    return r;
  }

  const Objective& objective_;
  const LearnOptions& o_;
  std::size_t n_, m_;
  std::vector<bool> own_excess_ = std::vector<bool>(m_, false);  ///< objective supplies excess j
  SearchCoordinates coordinates_;
  double radius_;
  std::vector<Run> runs_;
  std::vector<double> best_after_;
  Models models_;
  Step pending_step_;
  double best_f_for_ei_ = kInf;
};

}  // namespace

std::string_view learn_stop_name(LearnStop stop) {
  return util::entry_of(kStops, stop).name;
}
std::string_view learn_stop_description(LearnStop stop) {
  return util::entry_of(kStops, stop).description;
}

std::string_view learn_model_name(LearnModel model) {
  return util::entry_of(kModels, model).name;
}
std::vector<std::string> learn_model_names() {
  return util::names_of(kModels);
}
LearnModel learn_model_from_name(std::string_view name) {
  if (const auto* m = util::entry_named(kModels, name)) return m->value;
  throw std::invalid_argument("unknown learn model '" + std::string(name) + "' (expected " +
                              util::joined(learn_model_names()) + ")");
}

int initial_design_size(std::size_t dimension) {
  if (dimension <= 1) return 3;
  const int n = static_cast<int>(dimension);
  return (n + 1) * (n + 2) / 2;
}

void LearnOptions::validate(std::size_t dimension) const {
  MinimizeOptions bounds;
  bounds.lower = lower;
  bounds.upper = upper;
  bounds.log_offset = log_offset;
  bounds.requirement_bounds = requirement_bounds;
  bounds.validate(dimension);
  if (budget < 2) {
    throw std::invalid_argument("budget = " + std::to_string(budget) + ": must be >= 2");
  }
  if (initial_points < 0 || initial_points > budget) {
    throw std::invalid_argument("initial_points = " + std::to_string(initial_points) +
                                ": must be in 0..budget (" + std::to_string(budget) + ")");
  }
  if (batch < 1 || batch > 64) {
    throw std::invalid_argument("batch = " + std::to_string(batch) + ": must be in 1..64");
  }
  committee.validate();
  kriging.validate();
  if (!(improvement_tolerance > 0 && improvement_tolerance < 1)) {
    throw std::invalid_argument("improvement_tolerance = " +
                                util::number_text(improvement_tolerance) + ": must be in (0, 1)");
  }
  if (!(min_radius > 0 && min_radius <= initial_radius && initial_radius <= 0.5)) {
    throw std::invalid_argument("trust region: need 0 < min_radius <= initial_radius <= 0.5, got " +
                                util::number_text(min_radius) + " and " +
                                util::number_text(initial_radius));
  }
  if (patience < 1) {
    throw std::invalid_argument("patience = " + std::to_string(patience) + ": must be >= 1");
  }
}

LearnResult learn_minimize(const Objective& objective, const LearnOptions& options) {
  options.validate(objective.dimension());
  if (options.requirement_bounds.size() != objective.requirement_names().size()) {
    throw std::invalid_argument(
        "requirement_bounds has " + std::to_string(options.requirement_bounds.size()) +
        " entries for the objective's " + std::to_string(objective.requirement_names().size()) +
        " requirement metrics");
  }
  return Loop(objective, options).run();
}

}  // namespace flextune::tune
