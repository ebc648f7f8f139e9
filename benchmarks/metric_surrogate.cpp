// The surrogate of the DESIGN §9 metrics (issue 9: tuning to requirements with the
// surrogate strategies), measured in two steps that never share data:
//
//   ./build/benchmarks/metric_surrogate --choose [--folds 5]
//       Chooses each metric's target transform: k-fold cross-validation on the training
//       set alone (400 LHS patterns, default domain, seed 1: the default surrogate's data)
//       of the candidate fits below; NMSE and r on the metric and on its transformed scale,
//       and for the requirement metrics the wrong holds/violated verdicts at typical
//       bounds. The winners are surrogate::default_output_fits().
//
//   ./build/benchmarks/metric_surrogate [--fresh-n 600] [--fresh-seed 2027] [--outputs a,b]
//       Builds the default surrogate with every metric as an output (or those of
//       --outputs) from an empty cache folder, timed, then once more from the cache, and
//       evaluates it on fresh uniform-random patterns drawn after the choice was fixed: NMSE
//       and r per metric on the metric and on its transformed scale, and the wrong verdicts
//       at the bounds.
//
// Data sets and the cache live in --dir (default ./metric_surrogate_work), so a rerun
// reuses the simulator runs.
#include <flextune/data/generate.hpp>
#include <flextune/surrogate/train.hpp>
#include <flextune/tune/default_surrogate.hpp>
#include <flextune/util/number_text.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <limits>
#include <map>
#include <numeric>
#include <string>
#include <thread>
#include <vector>

using namespace flextune;
namespace fs = std::filesystem;

namespace {

struct Bound {
  const char* metric;
  double value;
};
// Typical requirement bounds (DESIGN §8's study file and the issue).
constexpr Bound kBounds[] = {{"settling_time_s", 2.5},    {"settling_time_s", 3.0},
                             {"overshoot_percent", 2.0},  {"overshoot_percent", 5.0},
                             {"peak_abs_command_V", 250}, {"peak_abs_command_V", 300}};

data::Dataset dataset(const fs::path& out, std::size_t n, data::DesignKind design,
                      std::uint64_t seed) {
  data::GenerateOptions g;
  g.n = n;
  g.design = design;
  g.seed = seed;
  g.record_metrics = true;
  g.out = out;
  data::GenerateSummary s;
  const data::Dataset d = data::generate(g, {}, &s);
  std::printf("%s: %zu patterns (%zu unstable), %zu computed, %.1f s\n", out.c_str(), d.size(),
              d.size() - d.stable_count(), s.computed_rows, s.wall_time_s);
  return d;
}

data::Dataset subset(const data::Dataset& d, const std::vector<std::size_t>& rows) {
  data::Dataset s;
  s.domain = d.domain;
  s.source = d.source;
  s.metric_names = d.metric_names;
  s.metric_values.assign(d.metric_names.size(), {});
  for (std::size_t r : rows) {
    s.inputs.push_back(d.inputs[r]);
    s.criterion.push_back(d.criterion[r]);
    s.stable.push_back(d.stable[r]);
    s.index.push_back(d.index[r]);
    for (std::size_t m = 0; m < d.metric_names.size(); ++m) {
      s.metric_values[m].push_back(d.metric_values[m][r]);
    }
  }
  return s;
}

// Predictions of one output on rows of a data set, with the truth beside them.
struct Scored {
  std::vector<double> y, y_hat, z, z_hat;  ///< stable rows with a finite value
  std::vector<double> all_y, all_y_hat;    ///< every stable row (y may be +inf)
};

void score(const surrogate::Model& model, std::size_t k, const data::Dataset& d,
           const std::vector<std::size_t>& rows, Scored& s) {
  const surrogate::OutputScaling& sc = model.outputs()[k].scaling;
  const std::vector<double>& column = *d.metric_column(sc.name);
  for (std::size_t r : rows) {
    if (!d.stable[r]) continue;
    const double zh = model.predict_transformed(k, d.inputs[r].data());
    s.all_y.push_back(column[r]);
    s.all_y_hat.push_back(sc.inverse(zh));
    if (!std::isfinite(column[r])) continue;
    s.y.push_back(column[r]);
    s.y_hat.push_back(sc.inverse(zh));
    s.z.push_back(sc.transform(column[r]));
    s.z_hat.push_back(zh);
  }
}

// Wrong verdicts at a bound over stable rows: predicted holds where it is violated (the
// tuner would trust a bad design), and predicted violated where it holds.
struct Verdicts {
  std::size_t false_holds = 0, false_violated = 0, rows = 0;
};
Verdicts verdicts(const Scored& s, double bound) {
  Verdicts v;
  for (std::size_t i = 0; i < s.all_y.size(); ++i) {
    const bool holds = s.all_y[i] <= bound, predicted = s.all_y_hat[i] <= bound;
    v.false_holds += predicted && !holds;
    v.false_violated += !predicted && holds;
    ++v.rows;
  }
  return v;
}

void print_scores(const char* label, const std::string& metric, const std::string& fit,
                  const Scored& s) {
  const surrogate::FitMetrics m = surrogate::fit_metrics(s.y, s.y_hat, s.z, s.z_hat);
  std::printf("%-24s %-34s %4zu  NMSE %9.4g  r %7.4f | transformed NMSE %9.4g  r %7.4f", label,
              fit.c_str(), m.count, m.nmse, m.r, m.nmse_log, m.r_log);
  for (const Bound& b : kBounds) {
    if (metric != b.metric) continue;
    const Verdicts v = verdicts(s, b.value);
    std::printf("  | <= %g: %zu+%zu wrong of %zu", b.value, v.false_holds, v.false_violated,
                v.rows);
  }
  std::printf("\n");
}

std::string fit_text(const surrogate::OutputFit& f) {
  std::string t = !f.log          ? std::string("linear")
                  : f.offset == 0 ? std::string("log(y)")
                                  : "log(y + " + util::number_text(f.offset) + ")";
  return t + (f.censor_unstable ? "" : ", unstable left out");
}

// The candidates: linear and log for every metric, offsets where the metric is 0 on part
// of the domain, and unstable rows left out instead of censored.
std::map<std::string, std::vector<surrogate::OutputFit>> candidates() {
  using F = surrogate::OutputFit;
  std::map<std::string, std::vector<F>> c;
  for (const std::string& m : data::recorded_metric_names()) {
    c[m] = {F{false, 0, true}, F{true, 0, true}, F{true, 0, false}};
  }
  c["overshoot_percent"] = {F{false, 0, true}, F{true, 0.01, true}, F{true, 0.1, true},
                            F{true, 1, true},  F{true, 0.1, false}, F{false, 0, false}};
  c["final_error_deg"] = {F{false, 0, true}, F{true, 1e-5, true}, F{true, 1e-4, true},
                          F{true, 1e-3, true}, F{true, 1e-4, false}};
  c["rise_time_s"] = {F{false, 0, true}, F{true, 0, true}, F{false, 0, false}, F{true, 0, false}};
  return c;
}

int choose(const data::Dataset& train, int folds) {
  const auto cands = candidates();
  std::size_t rounds = 0;
  for (const auto& [name, list] : cands) rounds = std::max(rounds, list.size());
  // Folds of a seeded permutation.
  std::vector<std::size_t> perm(train.size());
  std::iota(perm.begin(), perm.end(), std::size_t{0});
  data::Rng rng(20251);
  for (std::size_t i = perm.size(); i-- > 1;) std::swap(perm[i], perm[rng.below(i + 1)]);
  std::map<std::string, std::vector<Scored>> scored;  // metric → per candidate
  for (const auto& [name, list] : cands) scored[name].resize(list.size());
  const auto start = std::chrono::steady_clock::now();
  for (std::size_t round = 0; round < rounds; ++round) {
    // One training per fold fits every metric's candidate of this round at once.
    surrogate::TrainOptions o;
    o.seed = 1;
    o.test_fraction = 0;
    for (const auto& [name, list] : cands) {
      if (round < list.size()) {
        o.outputs.push_back(name);
        o.output_fits[name] = list[round];
      }
    }
    for (int f = 0; f < folds; ++f) {
      std::vector<std::size_t> fit_rows, held_out;
      for (std::size_t i = 0; i < perm.size(); ++i) {
        (static_cast<int>(i % static_cast<std::size_t>(folds)) == f ? held_out : fit_rows)
            .push_back(perm[i]);
      }
      std::sort(fit_rows.begin(), fit_rows.end());
      std::sort(held_out.begin(), held_out.end());
      const surrogate::TrainSummary t = surrogate::train(subset(train, fit_rows), o);
      for (std::size_t k = 1; k < t.model.output_names().size(); ++k) {
        const std::string& name = t.model.output_names()[k];
        score(t.model, k, train, held_out, scored[name][round]);
      }
      std::printf("round %zu fold %d done (%.0f s)\n", round + 1, f + 1,
                  std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
      std::fflush(stdout);
    }
  }
  std::printf(
      "\n%d-fold cross-validation on %s (%zu patterns), stable rows of the held-out "
      "folds; 'a+b wrong': predicted holds where violated + predicted violated where "
      "it holds\n",
      folds, train.source.c_str(), train.size());
  for (const auto& [name, list] : cands) {
    for (std::size_t c = 0; c < list.size(); ++c) {
      print_scores(name.c_str(), name, fit_text(list[c]), scored[name][c]);
    }
  }
  return 0;
}

int evaluate(const fs::path& dir, const data::Dataset& fresh,
             const std::vector<std::string>& outputs) {
  tune::DefaultSurrogateOptions o;
  o.outputs = outputs;
  o.cache_dir = dir / "cache";
  fs::remove_all(o.cache_dir);  // from an empty cache
  const auto cpu0 = std::clock();
  const tune::DefaultSurrogate built = tune::default_surrogate(o);
  const double cpu_s = static_cast<double>(std::clock() - cpu0) / CLOCKS_PER_SEC;
  const tune::DefaultSurrogate cached = tune::default_surrogate(o);
  double load[1] = {0};
  (void)getloadavg(load, 1);
  std::printf(
      "default surrogate with %zu outputs: built in %.1f s wall (%.1f s CPU) on %u "
      "threads, load average %.1f; from the cache in %.3f s (%s)\n",
      built.model.output_names().size(), built.build_time_s, cpu_s,
      std::thread::hardware_concurrency(), load[0], cached.build_time_s,
      cached.from_cache ? "cached" : "NOT CACHED");
  std::vector<std::size_t> rows(fresh.size());
  std::iota(rows.begin(), rows.end(), std::size_t{0});
  std::printf("\nfresh: %s, %zu patterns (%zu stable)\n", fresh.source.c_str(), fresh.size(),
              fresh.stable_count());
  for (std::size_t k = 1; k < built.model.output_names().size(); ++k) {
    Scored s;
    score(built.model, k, fresh, rows, s);
    print_scores(built.model.output_names()[k].c_str(), built.model.output_names()[k],
                 built.model.outputs()[k].scaling.text(), s);
  }
  const surrogate::FitMetrics c = surrogate::evaluate_fit(built.model, fresh);
  const surrogate::ClassMetrics cls = surrogate::evaluate_classifier(built.model, fresh);
  std::printf(
      "criterion: NMSE %.4g r %.4f, log C: NMSE %.4g r %.4f; classifier: %zu/%zu "
      "unstable flagged, %zu/%zu stable flagged\n",
      c.nmse, c.r, c.nmse_log, c.r_log, cls.unstable_flagged, cls.unstable, cls.stable_flagged,
      cls.stable);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  bool do_choose = false;
  int folds = 5;
  std::size_t fresh_n = 600;
  std::uint64_t fresh_seed = 2027;
  fs::path dir = "metric_surrogate_work";
  std::vector<std::string> outputs = data::recorded_metric_names();
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool value = i + 1 < argc;
    if (a == "--choose") {
      do_choose = true;
    } else if (a == "--folds" && value) {
      folds = std::max(2, std::atoi(argv[++i]));
    } else if (a == "--fresh-n" && value) {
      fresh_n = std::strtoul(argv[++i], nullptr, 10);
    } else if (a == "--fresh-seed" && value) {
      fresh_seed = std::strtoull(argv[++i], nullptr, 10);
    } else if (a == "--dir" && value) {
      dir = argv[++i];
    } else if (a == "--outputs" && value) {
      outputs.clear();
      std::string list = argv[++i], item;
      for (std::size_t p = 0; p <= list.size(); ++p) {
        if (p == list.size() || list[p] == ',') {
          outputs.push_back(item);
          item.clear();
        } else {
          item += list[p];
        }
      }
    } else {
      std::fprintf(stderr,
                   "usage: metric_surrogate [--choose [--folds 5]] [--fresh-n 600] "
                   "[--fresh-seed 2027] [--outputs a,b] [--dir metric_surrogate_work]\n");
      return 2;
    }
  }
  fs::create_directories(dir);
  if (do_choose) return choose(dataset(dir / "train.csv", 400, data::DesignKind::lhs, 1), folds);
  return evaluate(dir,
                  dataset(dir / ("fresh" + std::to_string(fresh_seed) + ".csv"), fresh_n,
                          data::DesignKind::random, fresh_seed),
                  outputs);
}
