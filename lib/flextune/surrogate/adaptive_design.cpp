#include <flextune/surrogate/adaptive_design.hpp>
#include <flextune/util/number_text.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <thread>

namespace flextune::surrogate {

TrainOptions AdaptiveDesignOptions::default_screening() {
  TrainOptions t;
  t.committee = 3;
  t.restarts = 2;
  t.max_iterations = 1500;
  t.test_fraction = 0.0;
  return t;
}

void AdaptiveDesignOptions::validate() const {
  const auto fail = [](const std::string& what) {
    throw std::invalid_argument("adaptive design: " + what);
  };
  if (!(initial_fraction > 0 && initial_fraction <= 1)) {
    fail("initial_fraction = " + util::number_text(initial_fraction) + ": must be in (0, 1]");
  }
  if (rounds < 1) fail("rounds = " + std::to_string(rounds) + ": must be >= 1");
  if (candidates_per_point < 1 || candidates_per_point > kMaxCandidatesPerPoint) {
    fail("candidates_per_point = " + std::to_string(candidates_per_point) + ": must be in 1.." +
         std::to_string(kMaxCandidatesPerPoint));
  }
  if (!(disagreement_weight >= 0 && std::isfinite(disagreement_weight))) {
    fail("disagreement_weight = " + util::number_text(disagreement_weight) +
         ": must be finite and >= 0");
  }
  try {
    screening.validate();
  } catch (const std::invalid_argument& e) {
    fail(std::string("screening: ") + e.what());
  }
}

nlohmann::json AdaptiveDesignOptions::to_json() const {
  nlohmann::json j = {{"initial_design", "lhs"},
                      {"initial_fraction", initial_fraction},
                      {"rounds", rounds},
                      {"candidates_per_point", candidates_per_point},
                      {"screening",
                       {{"hidden", screening.hidden},
                        {"trainer", trainer_name(screening.trainer)},
                        {"committee", screening.committee},
                        {"restarts", screening.restarts},
                        {"max_iterations", screening.max_iterations},
                        {"patience", screening.patience}}}};
  // Recorded only when used, so that the data sets made before it existed still resume.
  if (disagreement_weight > 0) j["disagreement_weight"] = disagreement_weight;
  return j;
}

nlohmann::json adaptive_provenance(const data::GenerateOptions& options,
                                   const AdaptiveDesignOptions& adaptive) {
  nlohmann::json p = data::generation_provenance(options);
  p["design"] = "adaptive";
  p["adaptive"] = adaptive.to_json();
  return p;
}

namespace {

double squared_distance(const std::vector<double>& a, const std::vector<double>& b) {
  double s = 0;
  for (std::size_t i = 0; i < a.size(); ++i) s += (a[i] - b[i]) * (a[i] - b[i]);
  return s;
}

std::vector<std::vector<double>> scaled(std::vector<std::vector<double>> unit,
                                        const data::Domain& d) {
  for (auto& p : unit) p = d.from_unit(p);
  return unit;
}

}  // namespace

std::vector<std::size_t> choose_points(const Model& screening,
                                       const std::vector<std::vector<double>>& candidates,
                                       const std::vector<std::vector<double>>& existing,
                                       const data::Domain& domain, double top_log_c,
                                       std::size_t count, double disagreement_weight) {
  count = std::min(count, candidates.size());
  // Score: 1 at predicted stability 1/2 falling to 0 at certainty, plus how far the
  // predicted log C reaches into the top 4 (e-folds) of the stable range seen so far.
  std::vector<double> score(candidates.size());
  // Where the members disagree the data do not decide log C yet (query by committee):
  // the standard deviation of their log C, unbounded, in e-folds.
  const Output& criterion = screening.outputs().front();
  std::vector<double> u(screening.input_count());
  const auto spread = [&](std::size_t c) {
    screening.scale_inputs(candidates[c].data(), u.data());
    double sum = 0, sum2 = 0;
    for (const Mlp& member : criterion.committee) {
      const double z =
          criterion.scaling.mean + criterion.scaling.std * member.evaluate(u.data(), nullptr);
      sum += z;
      sum2 += z * z;
    }
    const double n = static_cast<double>(criterion.committee.size());
    return std::sqrt(std::max(0.0, sum2 / n - (sum / n) * (sum / n)));
  };
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    const double p = screening.stable_probability(candidates[c].data());
    const double log_c = screening.predict_log(candidates[c].data());
    score[c] = (1.0 - std::fabs(2.0 * p - 1.0)) + std::max(0.0, (log_c - (top_log_c - 4.0)) / 4.0);
    if (disagreement_weight > 0) score[c] += disagreement_weight * spread(c);
  }
  // A shortlist of the best scored, then greedy maximin among them (the shortlist keeps
  // the spread from pulling in unremarkable points; the weight from taking clusters).
  std::vector<std::size_t> order(candidates.size());
  std::iota(order.begin(), order.end(), 0);
  const std::size_t shortlist = std::min(candidates.size(), std::max<std::size_t>(5 * count, 200));
  std::partial_sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(shortlist),
                    order.end(), [&](std::size_t a, std::size_t b) {
                      return score[a] > score[b] || (score[a] == score[b] && a < b);
                    });
  order.resize(shortlist);

  std::vector<std::vector<double>> existing_unit;
  existing_unit.reserve(existing.size());
  for (const auto& e : existing) existing_unit.push_back(domain.to_unit(e));
  std::vector<std::vector<double>> z(shortlist);
  std::vector<double> nearest(shortlist, std::numeric_limits<double>::infinity());
  for (std::size_t s = 0; s < shortlist; ++s) {
    z[s] = domain.to_unit(candidates[order[s]]);
    for (const auto& e : existing_unit)
      nearest[s] = std::min(nearest[s], squared_distance(z[s], e));
  }
  std::vector<std::size_t> chosen;
  std::vector<char> taken(shortlist, 0);
  for (std::size_t k = 0; k < count; ++k) {
    std::size_t best = shortlist;
    double best_value = -1;
    for (std::size_t s = 0; s < shortlist; ++s) {
      if (taken[s]) continue;
      const double d = std::isinf(nearest[s]) ? 1e300 : nearest[s];
      const double value = d * (0.5 + score[order[s]]);
      if (value > best_value) {
        best_value = value;
        best = s;
      }
    }
    taken[best] = 1;
    chosen.push_back(order[best]);
    for (std::size_t s = 0; s < shortlist; ++s) {
      if (!taken[s]) nearest[s] = std::min(nearest[s], squared_distance(z[s], z[best]));
    }
  }
  return chosen;
}

data::Dataset generate_adaptive(const data::GenerateOptions& options,
                                const AdaptiveDesignOptions& adaptive,
                                const data::ProgressCallback& progress,
                                data::GenerateSummary* summary) {
  options.validate();
  adaptive.validate();
  // One lock for all stages, so that no other run writes the file between two of them.
  const std::optional<io::FileLock> out_lock = data::lock_output(options);
  data::GenerateOptions stage_options = options;
  stage_options.out_lock = data::GenerateOptions::OutLock::held_by_caller;
  const auto start = std::chrono::steady_clock::now();
  const nlohmann::json provenance = adaptive_provenance(options, adaptive);
  const std::size_t n = options.n;
  const std::size_t first = std::clamp<std::size_t>(
      static_cast<std::size_t>(std::lround(adaptive.initial_fraction * static_cast<double>(n))), 1,
      n);
  const auto stages = static_cast<std::size_t>(adaptive.rounds);
  if (stages > n - std::min(first, n)) {
    // Every further stage must choose at least one point; more stages than points left
    // would silently run fewer than asked.
    throw std::invalid_argument("adaptive design: rounds = " + std::to_string(stages) +
                                ": more than the " + std::to_string(n - std::min(first, n)) +
                                " patterns left after the initial stage of " +
                                std::to_string(first) + " (n = " + std::to_string(n) + ")");
  }

  // Progress over the whole run: each stage reports its cumulative count against n.
  data::ProgressCallback stage_progress;
  if (progress) {
    stage_progress = [&](const data::Progress& p) {
      data::Progress q = p;
      q.total = n;
      q.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      return progress(q);
    };
  }

  std::vector<std::vector<double>> points =
      scaled(data::unit_design(data::DesignKind::lhs, first, options.domain.size(), options.seed),
             options.domain);
  std::size_t computed = 0;
  std::vector<std::size_t> per_rank;  // summed over the stages
  const auto count_stage = [&](const data::GenerateSummary& st) {
    computed += st.computed_rows;
    per_rank.resize(std::max(per_rank.size(), st.patterns_per_rank.size()), 0);
    for (std::size_t r = 0; r < st.patterns_per_rank.size(); ++r) {
      per_rank[r] += st.patterns_per_rank[r];
    }
  };
  data::GenerateSummary stage;
  data::Dataset d =
      data::evaluate_points(stage_options, points, provenance, true, stage_progress, &stage);
  count_stage(stage);

  for (std::size_t r = 0; r < stages && points.size() < n && stage.complete; ++r) {
    const std::size_t remaining = n - points.size();
    const std::size_t count = (remaining + (stages - r) - 1) / (stages - r);  // even split
    TrainOptions screening = adaptive.screening;
    screening.seed = static_cast<unsigned>(options.seed + r);
    screening.threads = options.threads;
    TrainSummary screen;
    try {
      screen = train(d, screening);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument("adaptive design: cannot fit the screening model on the " +
                                  std::to_string(d.size()) + " patterns of stage " +
                                  std::to_string(r + 1) + " (" + e.what() +
                                  "); use more patterns or a larger --initial-fraction");
    }
    double top = -std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < d.size(); ++i) {
      if (d.stable[i]) {
        top = std::max(top, std::log(std::max(d.criterion[i], std::numeric_limits<double>::min())));
      }
    }
    const std::size_t pool = std::max<std::size_t>(2000, adaptive.candidates_per_point * count);
    const auto candidates =
        scaled(data::unit_design(data::DesignKind::sobol, pool, options.domain.size(),
                                 options.seed * 1000003ULL + r + 1),
               options.domain);
    for (std::size_t c : choose_points(screen.model, candidates, points, options.domain, top, count,
                                       adaptive.disagreement_weight)) {
      points.push_back(candidates[c]);
    }
    d = data::evaluate_points(stage_options, points, provenance, true, stage_progress, &stage);
    count_stage(stage);
  }
  if (summary) {
    *summary = data::GenerateSummary{};
    summary->computed_rows = computed;
    summary->resumed_rows = d.size() - std::min(d.size(), computed);
    summary->complete = d.size() == n;
    summary->ranks = options.farm ? options.farm->ranks() : 1;
    per_rank.resize(summary->ranks, 0);
    summary->patterns_per_rank = per_rank;
    summary->threads =
        options.threads ? options.threads : std::max(1U, std::thread::hardware_concurrency());
    summary->wall_time_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  return d;
}

}  // namespace flextune::surrogate
