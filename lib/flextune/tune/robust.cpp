// tune_robust(): the loop of robust.hpp's top comment.
#include <flextune/io/plant_file.hpp>
#include <flextune/surrogate/model_use.hpp>
#include <flextune/tune/archived_objective.hpp>
#include <flextune/tune/refinement.hpp>
#include <flextune/tune/robust.hpp>
#include <flextune/tune/run_farm.hpp>
#include <flextune/util/number_text.hpp>
#include <flextune/util/parallel_for.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>

namespace flextune::tune {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// An objective that runs each gains once (exact key): a robust loop returns to a candidate
// and re-evaluates samples it has seen, and an oracle run is the cost being counted.
class OnceObjective final : public Objective {
 public:
  explicit OnceObjective(std::unique_ptr<Objective> inner)
      : Objective(inner->gain_names(), inner->requirement_names()), inner_(std::move(inner)) {}
  Evaluation evaluate(const double* gains) const override {
    std::vector<double> key(gains, gains + dimension());
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      if (const auto it = runs_.find(key); it != runs_.end()) return it->second;
    }
    count();
    Evaluation e = inner_->evaluate(gains);
    const std::lock_guard<std::mutex> lock(mutex_);
    runs_.emplace(std::move(key), e);
    return e;
  }

 private:
  std::unique_ptr<Objective> inner_;
  mutable std::mutex mutex_;
  mutable std::map<std::vector<double>, Evaluation> runs_;
};

// The robust fold of per-sample evaluations: infeasible if any sample is (settling holds
// at every sample), J the measure of the J_i, each requirement value the worst (largest)
// over the samples — it holds at every sample exactly when it holds there.
Evaluation fold(const RobustObjectiveSpec& spec, const std::vector<Evaluation>& each,
                std::size_t requirements) {
  Evaluation out;
  out.requirement_values.assign(requirements, -kInf);
  std::vector<double> values;
  bool all_stable = true;
  for (std::size_t i = 0; i < each.size(); ++i) {
    const Evaluation& e = each[i];
    for (std::size_t j = 0; j < requirements && j < e.requirement_values.size(); ++j) {
      double& worst = out.requirement_values[j];
      worst = std::isnan(worst) || std::isnan(e.requirement_values[j])
                  ? kNaN
                  : std::max(worst, e.requirement_values[j]);
    }
    if (!e.feasible) {
      if (out.reason.empty()) out.reason = "at sample " + std::to_string(i + 1) + ": " + e.reason;
      all_stable = all_stable && e.stable();
      continue;
    }
    values.push_back(e.objective);
  }
  if (values.size() != each.size()) {
    out.feasible = false;
    out.unsettled = all_stable;
    out.objective = kInf;
    return out;
  }
  out.feasible = true;
  out.objective = spec.aggregate(values);
  return out;
}

// The robust objective of per-sample objectives (not owned), for minimize().
class FoldedObjective final : public Objective {
 public:
  FoldedObjective(std::vector<const Objective*> samples, RobustObjectiveSpec spec, bool parallel)
      : Objective(samples.front()->gain_names(), samples.front()->requirement_names()),
        samples_(std::move(samples)),
        spec_(spec),
        parallel_(parallel) {}
  std::vector<Evaluation> each(const double* gains) const {
    std::vector<Evaluation> out(samples_.size());
    util::parallel_for(samples_.size(), parallel_ ? oracle_threads() : 1U,
                       [&](std::size_t i) { out[i] = samples_[i]->evaluate(gains); });
    return out;
  }
  Evaluation evaluate(const double* gains) const override {
    count();
    return fold(spec_, each(gains), requirement_names().size());
  }

 private:
  std::vector<const Objective*> samples_;
  RobustObjectiveSpec spec_;
  bool parallel_;
};

// A point of the set as the worst-point search sees it: the parameters are the variables,
// the gains fixed; it minimises 1/J (so that minimize()'s log J is −log J). A point where
// the run does not settle is the worst there is: it scores the smallest value and stops
// nothing, but is remembered.
class WorstPointObjective final : public Objective {
 public:
  using RunAt = std::function<Evaluation(const std::vector<double>& point)>;
  WorstPointObjective(std::vector<std::string> parameter_names, RunAt run_at)
      : Objective(std::move(parameter_names)), run_at_(std::move(run_at)) {}
  Evaluation evaluate(const double* p) const override {
    count();
    const std::vector<double> point(p, p + dimension());
    const Evaluation e = run_at_(point);
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      seen_.emplace_back(point, e);
    }
    Evaluation score;
    score.feasible = true;
    score.objective = e.feasible && e.objective > 0 ? 1.0 / e.objective : 1e-300;
    return score;
  }
  std::vector<std::pair<std::vector<double>, Evaluation>> seen() const {
    const std::lock_guard<std::mutex> lock(mutex_);
    return seen_;
  }

 private:
  RunAt run_at_;
  mutable std::mutex mutex_;
  mutable std::vector<std::pair<std::vector<double>, Evaluation>> seen_;
};

// Which of two evaluations is worse for the design: not settled, then the larger J.
bool worse(const Evaluation& a, const Evaluation& b) {
  if (a.feasible != b.feasible) return !a.feasible;
  return a.objective > b.objective;
}

std::vector<double> range_of(const UncertaintySet& set, bool upper) {
  std::vector<double> v;
  for (const UncertainParameter& p : set.parameters) v.push_back(upper ? p.upper : p.lower);
  return v;
}

// A point where a sample's network was compared with the oracle: the search coordinates
// of the gains, J_oracle / J_network, and r_oracle − r_network per requirement.
struct Anchor {
  std::vector<double> coordinate;
  double ratio = 1;
  std::vector<double> shift;
};

// The network made to agree with the oracle at one anchor (zeroth order: J scaled,
// requirements shifted), or at two: the ratio and the shifts vary linearly along the line
// through them and are constant across it — a secant, first-order correction along the
// last step. Zeroth order alone cannot move a worst case held by one sample (scaling its
// J does not move its minimum); the secant carries the oracle's slope. The extrapolation
// is limited (below) and the ratio kept above a tenth of the smaller anchor ratio.
class SecantCorrected final : public Objective {
 public:
  SecantCorrected(const Objective& network, const MinimizeOptions& coordinates,
                  const std::vector<Anchor>& anchors)
      : Objective(network.gain_names(), network.requirement_names()),
        network_(network),
        coordinates_(coordinates),
        anchors_(anchors) {}
  Evaluation evaluate(const double* gains) const override {
    count();
    Evaluation e = network_.evaluate(gains);
    if (anchors_.empty()) return e;
    const Anchor& b = anchors_.back();
    double t = 0;
    const Anchor* a = anchors_.size() > 1 ? &anchors_[anchors_.size() - 2] : nullptr;
    if (a != nullptr) {
      double along = 0, length = 0;
      for (std::size_t i = 0; i < dimension(); ++i) {
        const double u = search_coordinate(coordinates_, i, gains[i]);
        const double step = b.coordinate[i] - a->coordinate[i];
        along += (u - a->coordinate[i]) * step;
        length += step * step;
      }
      // Linear up to a tenth of the coordinate range (or one anchor spacing) beyond the
      // anchors, constant further out. Clamping at one spacing instead made the steps no
      // longer than the last one: from anchors 1 % apart the loop crept (benchmarks/
      // robust_tune --seed 2, the mean, task 1: 1.2 % regret after four steps).
      const double reach = std::max(1.0, 0.1 / std::sqrt(length));
      t = std::clamp(along / length, -reach, 1 + reach) - 1.0;  // 0 at b, −1 at a
    }
    const auto at = [&](double vb, double va) { return a ? vb + t * (vb - va) : vb; };
    const double floor = 0.1 * (a ? std::min(a->ratio, b.ratio) : b.ratio);
    e.objective *= std::max(floor, at(b.ratio, a ? a->ratio : 0));
    for (std::size_t j = 0; j < b.shift.size(); ++j) {
      e.requirement_values[j] += at(b.shift[j], a ? a->shift[j] : 0);
    }
    return e;
  }

 private:
  const Objective& network_;
  const MinimizeOptions& coordinates_;
  const std::vector<Anchor>& anchors_;
};

// The nominal task with the payload of a point of the set.
Task task_at(const TuneRequest& nominal, const std::vector<UncertainParameter>& parameters,
             const std::vector<double>& point) {
  Task task = nominal.task;
  task.payload_mass_kg =
      plant_at(nominal.arm, nominal.task.payload_mass_kg, parameters, point).payload_kg;
  return task;
}

// The request's oracle at a point of the set (its payload and plant values), observing
// the metrics of `requirements` (none: J alone).
std::unique_ptr<OracleObjective> oracle_at_point(const TuneRequest& nominal,
                                                 const std::vector<UncertainParameter>& parameters,
                                                 const std::vector<double>& point,
                                                 const std::vector<sim::Metric>& requirements) {
  const PlantPoint plant = plant_at(nominal.arm, nominal.task.payload_mass_kg, parameters, point);
  Task task = nominal.task;
  task.payload_mass_kg = plant.payload_kg;
  return std::make_unique<OracleObjective>(plant.arm, task, nominal.gains, nominal.law,
                                           nominal.simulation_options(), nominal.objective,
                                           requirements);
}

// The oracle at a point through the request's archive when it has one (docs/archive.md);
// `hits`, when given, counts the evaluations the archive answered.
class PointOracle final : public Objective {
 public:
  PointOracle(std::unique_ptr<OracleObjective> oracle, archive::Archive* archive,
              std::atomic<long>* hits)
      : Objective(oracle->gain_names(), oracle->requirement_names()),
        oracle_(std::move(oracle)),
        archive_(archive),
        hits_(hits) {}
  Evaluation evaluate(const double* gains) const override {
    count();
    if (archive_ == nullptr) return oracle_->evaluate(gains);
    bool hit = false;
    Evaluation e = evaluate_through(*oracle_, *archive_, gains, &hit);
    if (hit && hits_ != nullptr) ++*hits_;
    return e;
  }

 private:
  std::unique_ptr<OracleObjective> oracle_;
  archive::Archive* archive_;
  std::atomic<long>* hits_;
};

std::unique_ptr<Objective> archived(std::unique_ptr<OracleObjective> oracle,
                                    const TuneRequest& request, std::atomic<long>* hits = nullptr) {
  return std::make_unique<PointOracle>(std::move(oracle), request.archive, hits);
}

// One point of the set with its objectives.
struct Sample {
  std::vector<double> point;
  bool added = false;
  std::unique_ptr<OnceObjective> oracle;
  std::unique_ptr<SurrogateObjective> surrogate;
  // Where the network and the oracle were compared (the last two points): the correction
  // makes them agree at both.
  std::vector<Anchor> anchors;
};

class RobustTuning {
 public:
  explicit RobustTuning(const RobustRequest& r)
      : request_(r),
        nominal_(r.nominal),
        spec_(r.robust),
        uncertainty_(with_automatic_samples(r.uncertainty, r.robust)),
        base_(base_search_options(r.nominal)) {
    for (const Requirement& q : nominal_.requirements) {
      requirement_names_.push_back(q.metric);
      requirement_metrics_.push_back(sim::parse_metric(q.metric));
    }
    uses_network_ = uses_surrogate(nominal_.strategy);
    if (uses_network_) {
      // The network must have been made for this oracle (plant, law, horizon, actuator
      // limit, integrator), as tune() checks: the uncertain payload is its input, the rest
      // of the plant is the nominal one.
      const std::string mismatch = surrogate::check_model_use(*nominal_.model, nominal_.model_use(),
                                                              nominal_.allow_model_mismatch);
      if (!mismatch.empty()) summary_.tuned.notes.push_back(mismatch);
    }
    local_method_ = requirement_names_.empty() ? Optimizer::bobyqa : Optimizer::cobyla;
    for (const auto& p : sample_points(uncertainty_)) add_sample(p, false);
    summary_.tuned.strategy = nominal_.strategy;
    summary_.tuned.gain_names = nominal_.gains;
    summary_.robust = spec_;
    for (const UncertainParameter& p : r.uncertainty.parameters)
      summary_.parameter_names.push_back(p.name);
  }

  RobustSummary run() {
    MinimizeResult best;
    std::vector<double> previous;
    for (int round = 0; round < request_.max_rounds; ++round) {
      const MinimizeResult candidate = tune_on_set(round, previous);
      previous = candidate.x;
      const std::vector<Evaluation> at = oracle_each(candidate.x);
      RobustRound report;
      report.gains = candidate.x;
      const Evaluation folded = fold(spec_, at, requirement_names_.size());
      report.robust_objective_oracle = folded.objective;
      best = as_result(candidate.x, folded, base_.requirement_bounds);
      if (!folded.feasible) {
        // The set itself says the design fails; there is nothing to search for. The
        // network's answer is not to be trusted: the oracle strategy takes over.
        report.oracle_evaluations = oracle_runs();
        summary_.rounds.push_back(report);
        if (uses_network_ && !fell_back_) {
          fell_back_ = true;
          summary_.tuned.fallback = Fallback::proposal_unsettled;
          summary_.tuned.notes.push_back(
              "the network's robust design does not settle at every sample (" + folded.reason +
              "); fell back to the oracle strategy");
          previous.clear();
          --round;
          continue;
        }
        break;
      }
      const auto [worst_point, worst] = search_worst(candidate.x, at);
      report.worst_point = worst_point;
      report.worst_objective = worst.feasible ? worst.objective : kInf;
      report.added = should_add(worst, at, folded);
      std::vector<double> joining = worst_point;
      Evaluation joining_evaluation = worst;
      if (!report.added && uses_verification_set()) {
        // The verification set: its worst failing point, if any, joins the tuning set.
        const std::vector<Evaluation> check = verification_each(candidate.x);
        for (std::size_t i = 0; i < check.size(); ++i) {
          if (should_add(check[i], at, folded) &&
              (!report.added || worse(check[i], joining_evaluation))) {
            report.added = true;
            joining = verification_[i]->point;
            joining_evaluation = check[i];
          }
        }
      }
      report.oracle_evaluations = oracle_runs();
      summary_.rounds.push_back(report);
      if (!report.added) break;
      add_sample(joining, true);
      correct_new_sample(candidate.x, joining_evaluation);
    }
    if (!best.feasible && uses_network_ && !fell_back_) {
      // The corrected network found no design that meets everything on the oracle: the
      // oracle's local method takes over from it on the robust objective (each step one
      // run per sample).
      fell_back_ = true;
      summary_.tuned.fallback = Fallback::no_feasible_refinement;
      summary_.tuned.notes.push_back(
          "the network's robust design fails on the oracle; the oracle's local method refined "
          "it on the set");
      const MinimizeResult refined = oracle_search(1, best.x);
      const Evaluation folded = fold(spec_, oracle_each(refined.x), requirement_names_.size());
      const MinimizeResult checked = as_result(refined.x, folded, base_.requirement_bounds);
      if (better_result(checked, best)) best = checked;
    }
    report(best);
    return std::move(summary_);
  }

 private:
  // The measures other than the worst case are reported on the verification set; and
  // with requirements every measure checks them there: the worst-point search maximises J,
  // not a requirement's metric, which may peak between the samples elsewhere.
  bool uses_verification_set() const {
    return spec_.measure != RobustMeasure::worst_case || !requirement_names_.empty();
  }

  // The verification set's objectives, made when first needed.
  std::vector<Evaluation> verification_each(const std::vector<double>& gains) {
    if (verification_.empty()) {
      for (const auto& point : verification_points()) {
        auto v = std::make_unique<Sample>();
        v->point = point;
        verification_.push_back(std::move(v));
      }
    }
    // A verification point that is also a sample shares its runs.
    std::vector<const Objective*> view;
    for (auto& v : verification_) {
      const Objective* shared = nullptr;
      for (const auto& s : samples_) {
        if (s->point == v->point) shared = s->oracle.get();
      }
      if (shared == nullptr && !v->oracle) v->oracle = oracle_at(v->point);
      view.push_back(shared ? shared : v->oracle.get());
    }
    return FoldedObjective(view, spec_, true).each(gains.data());
  }

  std::vector<std::vector<double>> verification_points() const {
    UncertaintySet v = uncertainty_;
    const int m = static_cast<int>(sample_points(v).size());
    v.corners = false;
    v.samples = request_.verification_points > 0 ? request_.verification_points
                                                 : std::max(26, (5 * m + 1) / 2);
    if (v.parameters.size() == 1) {
      v.sampling = Sampling::grid;
      // CVaR on a grid: N with (1 − α)(N − 1) whole, so that the worst ⌈(1 − α)N⌉ span the
      // top (1 − α) of the range (26 for α = 0.8): on 28 points CVaR_0.8 moved by 0.9 %.
      if (request_.verification_points == 0 && spec_.measure == RobustMeasure::cvar) {
        v.samples = spec_.cvar_grid_count(v.samples, v.samples + 99, v.samples);
      }
    } else {
      v.sampling = Sampling::lhs;
      v.seed = request_.uncertainty.seed + 1;
    }
    v.samples = std::min(v.samples, kMaxUncertaintySamples);
    return sample_points(v);
  }

  std::unique_ptr<OnceObjective> oracle_at(const std::vector<double>& point) const {
    return std::make_unique<OnceObjective>(archived(
        oracle_at_point(nominal_, request_.uncertainty.parameters, point, requirement_metrics_),
        nominal_, &archive_hits_));
  }

  void add_sample(const std::vector<double>& point, bool added) {
    auto s = std::make_unique<Sample>();
    s->point = point;
    s->added = added;
    s->oracle = oracle_at(point);
    if (uses_network_) {
      const Task task = task_at(nominal_, request_.uncertainty.parameters, point);
      s->surrogate = std::make_unique<SurrogateObjective>(*nominal_.model, task, nominal_.gains,
                                                          nominal_.objective, requirement_names_);
    }
    samples_.push_back(std::move(s));
  }

  long oracle_runs() const {
    long n = 0;
    for (const auto& s : samples_) n += s->oracle->evaluations();
    for (const auto& s : verification_) n += s->oracle ? s->oracle->evaluations() : 0;
    return n + searched_runs_ + nominal_point_runs_;
  }

  std::vector<const Objective*> oracles() const {
    std::vector<const Objective*> v;
    for (const auto& s : samples_) v.push_back(s->oracle.get());
    return v;
  }

  std::vector<Evaluation> oracle_each(const std::vector<double>& gains) const {
    return FoldedObjective(oracles(), spec_, true).each(gains.data());
  }

  // The network of each sample with its correction, folded.
  MinimizeResult optimise_network(const MinimizeOptions& options, Stage stage) {
    std::vector<std::unique_ptr<SecantCorrected>> corrected;
    std::vector<const Objective*> view;
    for (const auto& s : samples_) {
      corrected.push_back(std::make_unique<SecantCorrected>(*s->surrogate, base_, s->anchors));
      view.push_back(corrected.back().get());
    }
    const FoldedObjective folded(view, spec_, false);
    MinimizeResult r = minimize(folded, options);
    // Counted as network evaluations: one per sample per candidate.
    const long evaluations = r.evaluations * static_cast<long>(samples_.size());
    summary_.tuned.stages.push_back(
        {stage, Evaluator::surrogate, options.optimizer, evaluations, r.termination});
    surrogate_evaluations_ += evaluations;
    return r;
  }

  // The network's (corrected) robust optimum: DIRECT-L, then the local method from it.
  MinimizeResult propose() {
    const Budgets budgets = resolve_budgets(nominal_);
    MinimizeOptions global = base_;
    global.optimizer = Optimizer::direct_l;
    global.max_evaluations = budgets.surrogate_budget;
    const MinimizeResult found = optimise_network(global, Stage::search);
    if (!std::isfinite(found.violation)) return found;
    MinimizeOptions local = base_;
    local.optimizer = local_method_;
    local.start = found.x;
    local.max_evaluations = requirement_names_.empty() ? 100 : 400;
    local.initial_step = 0.02;
    local.x_tolerance = std::min(base_.x_tolerance, 1e-6);
    const MinimizeResult polished = optimise_network(local, Stage::polish);
    return better_result(polished, found) ? polished : found;
  }

  // Each sample's network made to agree with the oracle at `gains` (where both settle).
  void correct_at(const std::vector<double>& gains, const std::vector<Evaluation>& oracle,
                  const std::vector<bool>& ran) {
    for (std::size_t i = 0; i < samples_.size(); ++i) {
      if (ran[i]) correct(*samples_[i], gains, oracle[i]);
    }
  }
  void correct_at(const std::vector<double>& gains, const std::vector<Evaluation>& oracle) {
    correct_at(gains, oracle, std::vector<bool>(samples_.size(), true));
  }

  // The samples the measure depends on at `gains`, by the corrected networks: for the worst
  // case those within 10 % of the largest predicted J, for CVaR those within 10 % of the
  // k-th largest (k = ⌈(1 − α) M⌉); every sample for the mean and mean + k·std, and with
  // requirements (any sample can break one).
  std::vector<bool> active_samples(const std::vector<double>& gains) const {
    const std::size_t m = samples_.size();
    std::vector<bool> active(m, true);
    const bool selective =
        requirement_names_.empty() &&
        (spec_.measure == RobustMeasure::worst_case || spec_.measure == RobustMeasure::cvar);
    if (!selective) return active;
    std::vector<double> predicted(m);
    for (std::size_t i = 0; i < m; ++i) {
      const SecantCorrected net(*samples_[i]->surrogate, base_, samples_[i]->anchors);
      const Evaluation e = net.evaluate(gains.data());
      predicted[i] = e.feasible ? e.objective : kInf;
    }
    std::vector<double> sorted = predicted;
    std::sort(sorted.begin(), sorted.end(), std::greater<>());
    const std::size_t k = spec_.measure == RobustMeasure::cvar ? spec_.cvar_count(m) : 1;
    const double threshold = 0.9 * sorted[k - 1];
    for (std::size_t i = 0; i < m; ++i) active[i] = !(predicted[i] < threshold);
    return active;
  }

  // The oracle at the active samples (in parallel), the corrected network at the others.
  std::vector<Evaluation> mixed_each(const std::vector<double>& gains,
                                     const std::vector<bool>& active) const {
    std::vector<Evaluation> out(samples_.size());
    util::parallel_for(samples_.size(), oracle_threads(), [&](std::size_t i) {
      if (active[i]) {
        out[i] = samples_[i]->oracle->evaluate(gains.data());
      } else {
        out[i] = SecantCorrected(*samples_[i]->surrogate, base_, samples_[i]->anchors)
                     .evaluate(gains.data());
      }
    });
    return out;
  }
  void correct(Sample& s, const std::vector<double>& gains, const Evaluation& oracle) {
    const Evaluation predicted = s.surrogate->evaluate(gains.data());
    if (!oracle.feasible || !predicted.feasible || !(predicted.objective > 0)) return;
    Anchor anchor;
    for (std::size_t i = 0; i < gains.size(); ++i)
      anchor.coordinate.push_back(search_coordinate(base_, i, gains[i]));
    anchor.ratio = oracle.objective / predicted.objective;
    for (std::size_t j = 0; j < requirement_names_.size(); ++j) {
      const double d = oracle.requirement_values[j] - predicted.requirement_values[j];
      anchor.shift.push_back(std::isfinite(d) ? d : 0.0);
    }
    // A second anchor at (almost) the same point would make the line meaningless.
    if (!s.anchors.empty()) {
      double distance = 0;
      for (std::size_t i = 0; i < gains.size(); ++i)
        distance =
            std::max(distance, std::fabs(anchor.coordinate[i] - s.anchors.back().coordinate[i]));
      if (distance < 1e-6) s.anchors.pop_back();
    }
    s.anchors.push_back(std::move(anchor));
    if (s.anchors.size() > 2) s.anchors.erase(s.anchors.begin());
  }
  void correct_new_sample(const std::vector<double>& gains, const Evaluation& oracle) {
    if (uses_network_) correct(*samples_.back(), gains, oracle);
  }

  // The round's candidate on the set as it is now.
  MinimizeResult tune_on_set(int round, const std::vector<double>& previous) {
    if (fell_back_) return oracle_search(previous.empty() ? 0 : round, previous);
    switch (nominal_.strategy) {
      case Strategy::surrogate:
        return propose();
      case Strategy::surrogate_then_oracle:
        return propose_and_correct();
      case Strategy::oracle:
        return oracle_search(round, previous);
      case Strategy::learn:
        break;  // refused by RobustRequest::validate()
      case Strategy::sweep: {
        MinimizeOptions grid = base_;
        grid.optimizer = Optimizer::grid;
        grid.log_offset.clear();
        grid.max_evaluations = nominal_.sweep_points;
        return oracle_stage(grid, Stage::search);
      }
    }
    throw std::logic_error("a strategy outside its enum");
  }

  MinimizeResult oracle_stage(const MinimizeOptions& options, Stage stage) {
    const long before = oracle_runs();
    const FoldedObjective folded(oracles(), spec_, true);
    MinimizeResult r = minimize(folded, options);
    summary_.tuned.stages.push_back(
        {stage, Evaluator::oracle, options.optimizer, oracle_runs() - before, r.termination});
    return r;
  }

  // The oracle strategy on the robust objective: DIRECT-L and a polish in the first round
  // (the budgets count robust evaluations, each one run per sample); later rounds polish
  // from the previous answer on the grown set.
  MinimizeResult oracle_search(int round, const std::vector<double>& previous) {
    const Budgets budgets = resolve_budgets(nominal_);
    const int polish = std::max(budgets.oracle_polish_budget, 4);
    MinimizeResult global;
    std::vector<double> start = previous;
    if (round == 0) {
      MinimizeOptions o = base_;
      o.optimizer = Optimizer::direct_l;
      o.max_evaluations = std::max(1, budgets.oracle_budget - polish);
      global = oracle_stage(o, Stage::search);
      if (!std::isfinite(global.violation)) return global;
      start = global.x;
    }
    MinimizeOptions p = base_;
    p.optimizer = local_method_;
    p.start = start;
    p.max_evaluations = polish;
    const MinimizeResult local = oracle_stage(p, Stage::polish);
    return round == 0 && !better_result(local, global) ? global : local;
  }

  // surrogate-then-oracle: the corrected network's optimum, the oracle on every sample
  // there, the corrections moved there, until the candidate stops moving or the corrected
  // network predicts less than 0.1 % improvement.
  MinimizeResult propose_and_correct() {
    MinimizeResult candidate = propose();
    StageReport steps{Stage::corrected_steps, Evaluator::oracle, local_method_, 0,
                      Termination::budget};
    const long before = oracle_runs();
    MinimizeResult best;
    bool evaluated = false;
    // The oracle on the set at x (`partial`: on the samples the measure depends on, the
    // corrected network for the others), remembered as `best` when complete and better.
    std::vector<bool> active(samples_.size(), true);
    std::vector<std::pair<double, double>> visited;  // one gain: (coordinate, R) checked
    const auto check = [&](const std::vector<double>& x, bool partial) {
      active = partial ? active_samples(x) : std::vector<bool>(samples_.size(), true);
      const std::vector<Evaluation> at = mixed_each(x, active);
      const Evaluation here = fold(spec_, at, requirement_names_.size());
      if (here.feasible && x.size() == 1) {
        visited.emplace_back(search_coordinate(base_, 0, x[0]), here.objective);
      }
      if (!partial) {
        const MinimizeResult r = as_result(x, here, base_.requirement_bounds);
        if (!evaluated || better_result(r, best)) best = r;
        evaluated = true;
      }
      return std::make_pair(at, here);
    };
    const auto moved_from = [&](const std::vector<double>& a, const std::vector<double>& b) {
      for (std::size_t i = 0; i < a.size(); ++i) {
        if (std::fabs(search_coordinate(base_, i, a[i]) - search_coordinate(base_, i, b[i])) > 1e-3)
          return true;
      }
      return false;
    };
    bool candidate_checked = false;
    for (int step = 0; step < request_.corrections && std::isfinite(candidate.violation); ++step) {
      // The first check runs every sample (each gets its first anchor); later ones only
      // those the measure depends on, where it can tell (measured: benchmarks/robust_tune
      // --seed 6, CVaR_0.8, task 1: 76 runs with every sample at every step).
      const bool partial = step > 0;
      const auto [at, here] = check(candidate.x, partial);
      candidate_checked = !partial;
      if (!here.feasible) {
        steps.termination = Termination::unsettled_step;
        break;
      }
      correct_at(candidate.x, at, active);
      MinimizeResult next = propose();
      // No slope yet (one anchor): zeroth order may not move (a worst case held by one
      // sample) or promise too little to go on (benchmarks/robust_tune --seed 2, the mean,
      // task 1: stopped at 2.1 % regret). So the loop does not judge before every sample has
      // its secant: a step that moves is taken (its point becomes the second anchor), and
      // one that does not is replaced by a probe 2 % of the coordinate away (inwards at a
      // bound).
      const bool slope_unknown =
          candidate.x.size() == 1 && step + 1 < request_.corrections &&
          std::none_of(samples_.begin(), samples_.end(),
                       [](const std::unique_ptr<Sample>& q) { return q->anchors.size() >= 2; });
      if (slope_unknown && moved_from(next.x, candidate.x)) {
        candidate = next;
        candidate_checked = false;
        continue;
      }
      if (slope_unknown) {
        const double u = search_coordinate(base_, 0, candidate.x[0]);
        const std::vector<double> probe = {gain_at(0, u < 0.98 ? u + 0.02 : u - 0.02)};
        const auto [at_probe, here_probe] = check(probe, true);
        if (here_probe.feasible) correct_at(probe, at_probe, active);
        next = propose();
      }
      // Against the best the oracle has seen: a step back towards an earlier point that
      // promises nothing new ends the loop.
      const double predicted_gain =
          1 - next.objective / std::min(here.objective, best.feasible ? best.objective : kInf);
      // A candidate that breaks a requirement on the oracle is stepped from while the
      // corrected network moves it; one that meets them, while it predicts a gain.
      const bool meets =
          requirement_violation(here.requirement_values, base_.requirement_bounds) == 0;
      const bool moved = moved_from(next.x, candidate.x);
      if (!moved || (meets && next.feasible && predicted_gain < 1e-3)) {
        steps.termination = moved ? Termination::f_tolerance : Termination::x_tolerance;
        break;
      }
      candidate = next;
      candidate_checked = false;
    }
    // One gain: the oracle's own values at the points the loop checked decide a last step.
    // The loop stops when the corrected networks promise little, which they can do with the
    // slope still wrong (benchmarks/robust_tune --seed 10: 1.3–1.5 % regret on 5 of 24
    // loops); a parabola through the three best checked points, when convex with its
    // vertex inside their span, is the oracle's own estimate of the optimum.
    if (candidate.x.size() == 1 && visited.size() >= 3 && request_.corrections > 0) {
      std::sort(visited.begin(), visited.end(),
                [](const auto& a, const auto& b) { return a.second < b.second; });
      const auto [u0, r0] = visited[0];
      const auto [u1, r1] = visited[1];
      const auto [u2, r2] = visited[2];
      const double d1 = (r1 - r0) / (u1 - u0), d2 = (r2 - r0) / (u2 - u0);
      const double c = (d2 - d1) / (u2 - u1);  // curvature / 2
      if (c > 0 && std::isfinite(c)) {
        const double b = d1 - c * (u1 - u0);  // slope at u0
        const double vertex = u0 - b / (2 * c);
        const double lo = std::min({u0, u1, u2}), hi = std::max({u0, u1, u2});
        const double predicted = r0 + b * (vertex - u0) + c * (vertex - u0) * (vertex - u0);
        const std::vector<double> x = {gain_at(0, std::clamp(vertex, 0.0, 1.0))};
        if (vertex > lo && vertex < hi && predicted < r0 * (1 - 1e-3) &&
            moved_from(x, candidate.x)) {
          // Its active samples first; it replaces the candidate only if it is better there
          // (then every sample runs at it below; else at the candidate).
          const auto [at_vertex, here_vertex] = check(x, true);
          if (here_vertex.feasible && here_vertex.objective < r0) {
            if (!candidate_checked && !evaluated) (void)check(candidate.x, false);
            candidate.x = x;
            candidate_checked = false;
          }
        }
      }
    }
    if (!candidate_checked && std::isfinite(candidate.violation)) (void)check(candidate.x, false);
    steps.evaluations = oracle_runs() - before;
    summary_.tuned.stages.push_back(steps);
    return evaluated ? best : candidate;
  }

  // The gain at search coordinate u of gain i (the inverse of search_coordinate).
  double gain_at(std::size_t i, double u) const {
    const double lo = base_.lower[i], hi = base_.upper[i];
    const double c = base_.log_offset.empty() ? 0.0 : base_.log_offset[i];
    if (c > 0) return std::min(hi, lo + c * std::expm1(u * std::log1p((hi - lo) / c)));
    return std::min(hi, lo + u * (hi - lo));
  }

  // The oracle's worst point of the set at `gains`, from the samples' evaluations `at`.
  std::pair<std::vector<double>, Evaluation> search_worst(const std::vector<double>& gains,
                                                          const std::vector<Evaluation>& at) {
    std::size_t worst = 0;
    for (std::size_t i = 1; i < at.size(); ++i) {
      if (worse(at[i], at[worst])) worst = i;
    }
    const UncertaintySet& set = request_.uncertainty;
    const std::size_t d = set.parameters.size();
    const int budget = request_.worst_search_budget > 0 ? request_.worst_search_budget
                                                        : (d == 1 ? 8 : 10 * static_cast<int>(d));
    // The samples' runs are known: the search asks for them again at no cost.
    std::map<std::vector<double>, Evaluation> known;
    for (std::size_t i = 0; i < at.size(); ++i) known.emplace(samples_[i]->point, at[i]);
    long runs = 0;
    const WorstPointObjective adversary(
        summary_.parameter_names, [&](const std::vector<double>& point) {
          if (const auto it = known.find(point); it != known.end()) return it->second;
          ++runs;
          return archived(oracle_at_point(nominal_, set.parameters, point, requirement_metrics_),
                          nominal_, &archive_hits_)
              ->evaluate(gains.data());
        });
    MinimizeOptions o;
    o.lower = range_of(set, false);
    o.upper = range_of(set, true);
    o.x_tolerance = 1e-3;
    std::vector<std::size_t> starts = {worst};
    if (d == 1) {
      // Brent inside the bracket of the worst sample's neighbours (the range's ends beyond
      // the first and last samples).
      double lo = o.lower[0], hi = o.upper[0];
      const double p = samples_[worst]->point[0];
      for (const auto& s : samples_) {
        const double q = s->point[0];
        if (q < p) lo = std::max(lo, q);
        if (q > p) hi = std::min(hi, q);
      }
      o.lower[0] = lo;
      o.upper[0] = hi;
      o.optimizer = Optimizer::brent;
      if (!(lo < hi)) starts.clear();  // a degenerate bracket: the sample is the point
    } else {
      // From the two worst samples, BOBYQA over the whole box.
      std::size_t second = worst == 0 ? 1 : 0;
      for (std::size_t i = 0; i < at.size(); ++i) {
        if (i != worst && worse(at[i], at[second])) second = i;
      }
      if (second != worst && at.size() > 1) starts.push_back(second);
      o.optimizer = Optimizer::bobyqa;
    }
    o.max_evaluations = budget;
    Termination termination = Termination::x_tolerance;
    if (d == 1 && !starts.empty() && at[worst].feasible) {
      o.start = samples_[worst]->point;
      if (!end_is_worst(adversary, at, worst, o)) termination = minimize(adversary, o).termination;
    } else {
      for (std::size_t start : starts) {
        o.start = samples_[start]->point;
        if (at[start].feasible) termination = minimize(adversary, o).termination;
      }
    }
    searched_runs_ += runs;
    summary_.tuned.stages.push_back(
        {Stage::worst_search, Evaluator::oracle, o.optimizer, runs, termination});
    std::pair<std::vector<double>, Evaluation> found{samples_[worst]->point, at[worst]};
    for (const auto& [point, e] : adversary.seen()) {
      if (worse(e, found.second)) found = {point, e};
    }
    return found;
  }

  // One parameter, the worst sample at an end of the range (where it usually is: J grows
  // with the payload): Brent would spend its budget closing in on the end. One run halfway
  // to the neighbour decides instead: J there below the end's, and the parabola through
  // the three points peaking no higher than the end (by the tolerance) inside, means the
  // end is the worst (true for every J with one hump or none between the samples). Else
  // Brent searches from there (`o.start` moved, the bracket narrowed). The runs go through
  // `adversary`, which remembers them.
  bool end_is_worst(const WorstPointObjective& adversary, const std::vector<Evaluation>& at,
                    std::size_t worst, MinimizeOptions& o) const {
    const UncertainParameter& range = request_.uncertainty.parameters.front();
    const double p = samples_[worst]->point[0];
    if (p != range.lower && p != range.upper) return false;
    const double q = p == range.lower ? o.upper[0] : o.lower[0];  // the neighbour
    std::size_t neighbour = worst;
    for (std::size_t i = 0; i < samples_.size(); ++i) {
      if (samples_[i]->point[0] == q) neighbour = i;
    }
    if (neighbour == worst || !at[neighbour].feasible) return false;
    double mid = 0.5 * (p + q);
    const Evaluation score = adversary.evaluate(&mid);
    const double jp = at[worst].objective, jq = at[neighbour].objective;
    if (!score.feasible || score.objective <= 1e-300) return true;  // unsettled: the worst
    const double jm = 1.0 / score.objective;
    if (jm >= jp) {
      o.start = {mid};
      return false;
    }
    // The parabola through (q, jq), (mid, jm), (p, jp) in t = (x − q)/(p − q) ∈ [0, 1]:
    // J = jq + b t + c t², with jm at t = ½.
    const double c = 2 * (jp + jq) - 4 * jm, b = jp - jq - c;
    if (c < 0) {
      const double t = -b / (2 * c);
      const double peak = jq + b * t + c * t * t;
      if (t > 0.5 && t < 1 && peak > jp * (1 + request_.worst_case_tolerance)) {
        o.start = {q + t * (p - q)};
        (p > q ? o.lower[0] : o.upper[0]) = mid;
        return false;
      }
    }
    return true;
  }

  // Whether the searched worst point joins the set: it breaks settling or a requirement
  // the set meets, or (worst case) it is worse than the set's worst beyond the tolerance.
  bool should_add(const Evaluation& worst, const std::vector<Evaluation>& at,
                  const Evaluation& folded) const {
    if (!worst.feasible) return true;
    if (requirement_violation(worst.requirement_values, base_.requirement_bounds) >
        requirement_violation(folded.requirement_values, base_.requirement_bounds)) {
      return true;
    }
    if (spec_.measure != RobustMeasure::worst_case) return false;
    double set_worst = 0;
    for (const Evaluation& e : at) set_worst = std::max(set_worst, e.objective);
    return worst.objective > set_worst * (1 + request_.worst_case_tolerance);
  }

  void report(const MinimizeResult& best) {
    RobustSummary& s = summary_;
    TuneSummary& t = s.tuned;
    t.gains = best.x;
    t.kvc = get_gain(nominal_.task.gains, "kvc");
    for (std::size_t i = 0; i < nominal_.gains.size(); ++i) {
      if (nominal_.gains[i] == "kvc") t.kvc = best.x[i];
    }
    const std::vector<Evaluation> at = oracle_each(best.x);
    Evaluation folded = fold(spec_, at, requirement_names_.size());
    s.robust_objective_samples = folded.objective;
    s.robust_objective_oracle = folded.objective;
    if (uses_verification_set()) {
      const std::vector<Evaluation> check = verification_each(best.x);
      const Evaluation verified = fold(spec_, check, requirement_names_.size());
      // The worst case is the worst seen (below); the other measures are the dense set's.
      if (spec_.measure != RobustMeasure::worst_case)
        s.robust_objective_oracle = verified.objective;
      for (std::size_t i = 0; i < check.size(); ++i) {
        RobustSample r;
        r.parameters = verification_[i]->point;
        r.objective_oracle = check[i].feasible ? check[i].objective : kInf;
        r.objective_surrogate = kNaN;
        r.settled = check[i].feasible;
        r.requirement_values = check[i].requirement_values;
        s.verification.push_back(r);
      }
      // Settling and every requirement at every point of both sets.
      std::vector<Evaluation> both = at;
      both.insert(both.end(), check.begin(), check.end());
      const Evaluation all = fold(spec_, both, requirement_names_.size());
      folded.feasible = all.feasible;
      folded.requirement_values = all.requirement_values;
      if (!all.feasible) folded.reason = all.reason;
    }
    // The worst point: the set's worst sample or a searched point worse than it.
    std::size_t worst = 0;
    for (std::size_t i = 0; i < at.size(); ++i) {
      if (worse(at[i], at[worst])) worst = i;
      RobustSample r;
      r.parameters = samples_[i]->point;
      r.objective_oracle = at[i].feasible ? at[i].objective : kInf;
      r.settled = at[i].feasible;
      r.requirement_values = at[i].requirement_values;
      r.added = samples_[i]->added;
      r.objective_surrogate = kNaN;
      if (samples_[i]->surrogate) {
        r.objective_surrogate = samples_[i]->surrogate->evaluate(best.x.data()).objective;
      }
      s.samples.push_back(r);
    }
    s.worst_case_parameters = samples_[worst]->point;
    s.worst_case_objective = at[worst].feasible ? at[worst].objective : kInf;
    if (!s.rounds.empty() && s.rounds.back().gains == best.x &&
        s.rounds.back().worst_objective > s.worst_case_objective) {
      s.worst_case_parameters = s.rounds.back().worst_point;
      s.worst_case_objective = s.rounds.back().worst_objective;
    }
    for (const RobustSample& v : s.verification) {
      if (v.objective_oracle > s.worst_case_objective) {
        s.worst_case_parameters = v.parameters;
        s.worst_case_objective = v.objective_oracle;
      }
    }
    // The worst case reported is the worst seen: a searched point within the tolerance of
    // the set's worst did not join the set, but is not forgotten.
    if (spec_.measure == RobustMeasure::worst_case && folded.feasible) {
      s.robust_objective_oracle = std::max(s.robust_objective_oracle, s.worst_case_objective);
    }
    s.robust_objective_surrogate = kNaN;
    std::vector<double> predicted_requirements(requirement_names_.size(), kNaN);
    if (uses_network_) {
      std::vector<Evaluation> predicted;
      for (const auto& sample : samples_)
        predicted.push_back(sample->surrogate->evaluate(best.x.data()));
      const Evaluation net = fold(spec_, predicted, requirement_names_.size());
      s.robust_objective_surrogate = net.objective;
      predicted_requirements = net.requirement_values;
    }
    // The nominal point at the robust gains (the study's own task and plant).
    const auto at_nominal =
        archived(std::make_unique<OracleObjective>(nominal_.arm, nominal_.task, nominal_.gains,
                                                   nominal_.law, nominal_.simulation_options(),
                                                   nominal_.objective, requirement_metrics_),
                 nominal_, &archive_hits_);
    const Evaluation nominal = at_nominal->evaluate(best.x.data());
    ++nominal_point_runs_;
    t.objective_oracle = nominal.feasible ? nominal.objective : kInf;
    t.objective_surrogate = kNaN;
    if (uses_network_) {
      const SurrogateObjective net(*nominal_.model, nominal_.task, nominal_.gains,
                                   nominal_.objective, requirement_names_);
      t.objective_surrogate = net.evaluate(best.x.data()).objective;
    }
    t.settled = folded.feasible;
    bool stable = true;
    for (const Evaluation& e : at) stable = stable && e.stable();
    t.stable = stable;
    std::vector<std::string> violated;
    for (std::size_t j = 0; j < nominal_.requirements.size(); ++j) {
      RequirementCheck c;
      c.metric = nominal_.requirements[j].metric;
      c.upper_bound = nominal_.requirements[j].upper_bound;
      c.oracle = folded.requirement_values[j];
      c.surrogate = predicted_requirements[j];  // the network's worst over the tuning set
      c.margin = c.upper_bound - c.oracle;
      c.holds = c.oracle <= c.upper_bound;
      if (!c.holds) violated.push_back(c.metric);
      t.requirements.push_back(c);
    }
    t.feasible = t.settled && violated.empty() && std::isfinite(s.robust_objective_oracle);
    if (!t.settled)
      t.notes.push_back("the design does not settle at every sample: " + folded.reason);
    for (const std::string& v : violated) {
      t.notes.push_back("requirement " + v + " fails at some sample of the set");
    }
    if (!s.rounds.empty() && s.rounds.back().added) {
      t.notes.push_back("the last round's worst point joined the set after " +
                        std::to_string(request_.max_rounds) +
                        " rounds: the set's worst may not be the range's");
    }
    for (std::size_t i = 0; i < nominal_.gains.size(); ++i) {
      const double c = search_coordinate(base_, i, best.x[i]);
      if (c <= 0.01 || c >= 0.99) t.at_bound.push_back(nominal_.gains[i]);
    }
    if (!t.stages.empty()) t.termination = t.stages.back().termination;
    t.oracle_evaluations = oracle_runs();
    t.archive_hits = archive_hits_.load();
    t.oracle_runs = t.oracle_evaluations - t.archive_hits;
    t.surrogate_evaluations = surrogate_evaluations_;
  }

  const RobustRequest& request_;
  const TuneRequest& nominal_;
  RobustObjectiveSpec spec_;
  UncertaintySet uncertainty_;  ///< the request's, its automatic sample count resolved
  MinimizeOptions base_;
  std::vector<std::string> requirement_names_;
  std::vector<sim::Metric> requirement_metrics_;
  bool uses_network_ = false, fell_back_ = false;
  Optimizer local_method_ = Optimizer::bobyqa;
  std::vector<std::unique_ptr<Sample>> samples_;
  std::vector<std::unique_ptr<Sample>> verification_;  ///< oracle only
  long searched_runs_ = 0, nominal_point_runs_ = 0, surrogate_evaluations_ = 0;
  /// Of the oracle evaluations counted in oracle_runs(): those the archive answered.
  mutable std::atomic<long> archive_hits_{0};
  RobustSummary summary_;
};

// J across the first parameter of the set (the others nominal) at the gains.
RobustCurve curve_for(const RobustRequest& r, const std::vector<double>& gains,
                      std::atomic<long>* hits) {
  RobustCurve c;
  const UncertainParameter& p = r.uncertainty.parameters.front();
  c.parameter = p.name;
  c.nominal = p.name == "payload_kg" ? r.nominal.task.payload_mass_kg
                                     : io::plant_json(r.nominal.arm)[p.name].get<double>();
  const int n = r.curve_points;
  c.values.resize(n);
  c.oracle.resize(n);
  c.surrogate.assign(n, kNaN);
  const TuneRequest& nominal = r.nominal;
  util::parallel_for(static_cast<std::size_t>(n), oracle_threads(), [&](std::size_t k) {
    // The last point exactly the upper end: lower + (upper − lower) can round past it
    // (0.2 + 0.4 = 0.6000000000000001), outside the set and a network's domain.
    const double value = n == 1 ? p.lower
                         : k + 1 == static_cast<std::size_t>(n)
                             ? p.upper
                             : std::min(p.upper, p.lower + (p.upper - p.lower) * k / (n - 1));
    c.values[k] = value;
    const Evaluation e =
        archived(oracle_at_point(nominal, {p}, {value}, {}), nominal, hits)->evaluate(gains.data());
    c.oracle[k] = e.feasible ? e.objective : kInf;
    if (nominal.model != nullptr && uses_surrogate(nominal.strategy)) {
      const SurrogateObjective net(*nominal.model, task_at(nominal, {p}, {value}), nominal.gains,
                                   nominal.objective);
      const Evaluation s = net.evaluate(gains.data());
      c.surrogate[k] = s.feasible ? s.objective : kInf;
    }
  });
  return c;
}

}  // namespace

void RobustRequest::validate() const {
  nominal.validate();
  uncertainty.validate();
  robust.validate();
  if (nominal.strategy == Strategy::learn) {
    throw std::invalid_argument(
        "strategy 'learn' tunes one plant; robust tuning over an uncertainty set takes "
        "surrogate-then-oracle, surrogate, oracle or sweep");
  }
  if (nominal.custom_oracle != nullptr) {
    throw std::invalid_argument(
        "uncertain: robust tuning varies the built-in simulator's plant; a custom oracle has "
        "no plant to vary");
  }
  if (uses_surrogate(nominal.strategy)) {
    for (const UncertainParameter& p : uncertainty.parameters) {
      if (p.name != "payload_kg") {
        throw std::invalid_argument("uncertain." + p.name + ": the network has no input for " +
                                    p.name + " (its inputs are the task and the gains), so the '" +
                                    std::string(strategy_name(nominal.strategy)) +
                                    "' strategy cannot tune over it: use strategy oracle or sweep");
      }
    }
  }
  if (!(worst_case_tolerance >= 0 && worst_case_tolerance < 1)) {
    throw std::invalid_argument("worst_case_tolerance = " +
                                util::number_text(worst_case_tolerance) + ": must be in [0, 1)");
  }
  if (max_rounds < 1 || max_rounds > 20) {
    throw std::invalid_argument("max_rounds = " + std::to_string(max_rounds) +
                                ": must be in 1..20");
  }
  if (corrections < 0 || corrections > 20) {
    throw std::invalid_argument("corrections = " + std::to_string(corrections) +
                                ": must be in 0..20");
  }
  if (worst_search_budget < 0 || worst_search_budget > 1000) {
    throw std::invalid_argument("worst_search_budget = " + std::to_string(worst_search_budget) +
                                ": must be in 0..1000 (0: automatic)");
  }
  if (verification_points < 0 || verification_points > kMaxUncertaintySamples) {
    throw std::invalid_argument("verification_points = " + std::to_string(verification_points) +
                                ": must be in 0.." + std::to_string(kMaxUncertaintySamples) +
                                " (0: automatic)");
  }
  if (curve_points < 0 || curve_points == 1 || curve_points > 1000) {
    throw std::invalid_argument("curve_points = " + std::to_string(curve_points) +
                                ": must be 0 (none) or in 2..1000");
  }
  // Every point of the set is a plant the simulator accepts (its corners bound each range).
  for (const auto& point : sample_points(uncertainty)) {
    (void)plant_at(nominal.arm, nominal.task.payload_mass_kg, uncertainty.parameters, point);
  }
  (void)plant_at(nominal.arm, nominal.task.payload_mass_kg, uncertainty.parameters,
                 range_of(uncertainty, false));
  (void)plant_at(nominal.arm, nominal.task.payload_mass_kg, uncertainty.parameters,
                 range_of(uncertainty, true));
}

RobustSummary tune_robust(const RobustRequest& request) {
  request.validate();
  if (uses_surrogate(request.nominal.strategy) && request.nominal.model == nullptr) {
    throw std::invalid_argument("strategy '" +
                                std::string(strategy_name(request.nominal.strategy)) +
                                "' needs a surrogate model");
  }
  const auto start = std::chrono::steady_clock::now();
  RobustSummary summary = RobustTuning(request).run();
  summary.tuned.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::atomic<long> report_hits{0};
  if (request.compare_nominal) {
    summary.has_nominal = true;
    summary.nominal = tune(request.nominal);
    // The nominal gains over the same set (the samples of the final set).
    std::vector<Evaluation> each;
    for (const RobustSample& s : summary.samples) {
      each.push_back(archived(oracle_at_point(request.nominal, request.uncertainty.parameters,
                                              s.parameters, {}),
                              request.nominal, &report_hits)
                         ->evaluate(summary.nominal.gains.data()));
    }
    summary.report_oracle_evaluations += static_cast<long>(each.size());
    summary.nominal_robust_objective_oracle = fold(request.robust, each, 0).objective;
    summary.price_of_robustness =
        summary.tuned.objective_oracle / summary.nominal.objective_oracle - 1;
  }
  if (request.curve_points > 0) {
    summary.robust_curve = curve_for(request, summary.tuned.gains, &report_hits);
    if (summary.has_nominal) {
      summary.nominal_curve = curve_for(request, summary.nominal.gains, &report_hits);
    }
    summary.report_oracle_evaluations +=
        static_cast<long>(summary.robust_curve.values.size() + summary.nominal_curve.values.size());
  }
  summary.report_archive_hits = report_hits.load();
  return summary;
}

}  // namespace flextune::tune
