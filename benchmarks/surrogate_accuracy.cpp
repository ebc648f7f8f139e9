// The criterion surrogate's accuracy on data it has never seen (issue 11, "a surrogate you
// can believe on new data"; docs/surrogate.md). One training design of --n patterns per
// --train-seeds seed is fitted with the training options given, and scored on every
// independent uniform-random set of --sets (each --set-n patterns): NMSE and Pearson r of
// log C over the set's stable patterns, and the classifier's verdicts. The figure of a set
// is the mean over the designs; the report gives every (design, set) cell, each set's mean,
// and the mean, minimum and maximum over the sets.
//
//   ./build/benchmarks/surrogate_accuracy --design adaptive --train-seeds 21-28
//       --sets 5001-5004 [--hidden 8,8,8 --committee 10 --restarts 2 ...] [--cv 10]
//
// The sets a choice is made on (validation sets, or --cv: K-fold cross-validation on each
// training design, pooled over its held-out stable patterns) must never be the sets the
// figure is reported on; docs/surrogate.md records which seeds played which role.
// Data sets are cached in --dir (default ./surrogate_accuracy_work), so a rerun reuses
// the simulator runs.
#include <flextune/data/generate.hpp>
#include <flextune/surrogate/adaptive_design.hpp>
#include <flextune/surrogate/distill.hpp>
#include <flextune/surrogate/train.hpp>
#include <flextune/util/number_text.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <numeric>
#include <stdexcept>
#include <string>
#include <vector>

using namespace flextune;
namespace fs = std::filesystem;

namespace {

double number(const std::string& text) {
  const auto v = util::parse_double(text);
  if (!v) throw std::invalid_argument("not a number: '" + text + "'");
  return *v;
}

// "21-28" or "21,23,30" (or both mixed).
std::vector<std::uint64_t> parse_seeds(const std::string& text) {
  std::vector<std::uint64_t> out;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    const std::size_t comma = std::min(text.find(',', pos), text.size());
    const std::string item = text.substr(pos, comma - pos);
    const std::size_t dash = item.find('-');
    if (dash == std::string::npos) {
      out.push_back(std::stoull(item));
    } else {
      const std::uint64_t a = std::stoull(item.substr(0, dash)),
                          b = std::stoull(item.substr(dash + 1));
      if (b < a) throw std::invalid_argument("seed range " + item + " runs backwards");
      for (std::uint64_t s = a; s <= b; ++s) out.push_back(s);
    }
    pos = comma + 1;
  }
  return out;
}

std::vector<int> parse_sizes(const std::string& text) {
  std::vector<int> out;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    const std::size_t comma = std::min(text.find(',', pos), text.size());
    out.push_back(std::stoi(text.substr(pos, comma - pos)));
    pos = comma + 1;
  }
  return out;
}

// "kvc:2e4,theta_ref_deg:0" (names with a log offset); "none" for no log inputs.
std::map<std::string, double> parse_log_inputs(const std::string& text) {
  std::map<std::string, double> out;
  if (text == "none") return out;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    const std::size_t comma = std::min(text.find(',', pos), text.size());
    const std::string item = text.substr(pos, comma - pos);
    const std::size_t colon = item.find(':');
    if (colon == std::string::npos)
      throw std::invalid_argument("--log-inputs: " + item + " needs name:offset");
    out[item.substr(0, colon)] = number(item.substr(colon + 1));
    pos = comma + 1;
  }
  return out;
}

data::Dataset training_design(const fs::path& dir, const std::string& design, std::size_t n,
                              std::uint64_t seed, double disagreement) {
  data::GenerateOptions g;
  g.n = n;
  g.seed = seed;
  g.out =
      dir / ("train_" + design + "_" + std::to_string(n) + "_" + std::to_string(seed) +
             (disagreement > 0 ? "_q" + util::number_text(disagreement) : std::string()) + ".csv");
  if (design == "adaptive") {
    surrogate::AdaptiveDesignOptions a;
    a.disagreement_weight = disagreement;
    return surrogate::generate_adaptive(g, a);
  }
  g.design = data::parse_design(design);
  return data::generate(g);
}

data::Dataset fresh_set(const fs::path& dir, std::size_t n, std::uint64_t seed) {
  data::GenerateOptions g;
  g.n = n;
  g.design = data::DesignKind::random;
  g.seed = seed;
  g.out = dir / ("set_random_" + std::to_string(n) + "_" + std::to_string(seed) + ".csv");
  return data::generate(g);
}

// --scaling-law (an experiment, not a model option): the mpid law u = Kp e + Kd ė +
// Kvc |δ| δ̇ on the linear arm scales exactly with the step: δ(t; θref, Kvc) =
// (θref/θ0) δ(t; θ0, Kvc θref/θ0), so C = (θref/θ0)² C(θ0, Mt, Kp, Kd, Kvc θref/θ0)
// (checked: simulate at 24°/2e5, 12°/4e5, 6°/8e5 gives C in the ratio 16:4:1 to 5
// digits). The network then learns a function of four variables: the data are mapped
// to Kvc' = Kvc θref/θ0, C' = C (θ0/θref)² here, and log C = log C' + 2 log(θref/θ0)
// when scoring. Needs the default domain's column order and no actuator limit.
constexpr double kTheta0 = 15.0;
data::Dataset scaled_by_law(const data::Dataset& d) {
  data::Dataset s = d;
  s.domain.variables[4].upper *= s.domain.variables[0].upper / kTheta0;
  s.domain.variables[4].lower *= s.domain.variables[0].lower / kTheta0;
  for (std::size_t r = 0; r < s.size(); ++r) {
    const double f = s.inputs[r][0] / kTheta0;
    s.inputs[r][4] *= f;
    s.criterion[r] /= f * f;
  }
  return s;
}
// NMSE and r of log C on the original scale for a model fitted on scaled_by_law data.
surrogate::FitMetrics evaluate_law(const surrogate::Model& model, const data::Dataset& d) {
  const data::Dataset s = scaled_by_law(d);
  std::vector<double> y, y_hat, z, z_hat;
  for (std::size_t r = 0; r < d.size(); ++r) {
    if (!d.stable[r]) continue;
    const double zh =
        model.predict_transformed(0, s.inputs[r].data()) + 2.0 * std::log(d.inputs[r][0] / kTheta0);
    y.push_back(d.criterion[r]);
    y_hat.push_back(std::exp(zh));
    z.push_back(std::log(d.criterion[r]));
    z_hat.push_back(zh);
  }
  return surrogate::fit_metrics(y, y_hat, z, z_hat);
}

// K-fold cross-validation on one design: NMSE and r of log C pooled over the held-out
// stable patterns (folds by a seeded permutation of the rows).
surrogate::FitMetrics cross_validate(const data::Dataset& d, const surrogate::TrainOptions& o,
                                     int folds, std::uint64_t seed) {
  std::vector<std::size_t> perm(d.size());
  std::iota(perm.begin(), perm.end(), std::size_t{0});
  data::Rng rng(seed * 2654435761ULL + 17);
  for (std::size_t i = perm.size(); i-- > 1;) std::swap(perm[i], perm[rng.below(i + 1)]);
  std::vector<double> y, y_hat, z, z_hat;
  for (int f = 0; f < folds; ++f) {
    std::vector<std::size_t> fit, held;
    for (std::size_t k = 0; k < perm.size(); ++k) {
      (static_cast<int>(k % static_cast<std::size_t>(folds)) == f ? held : fit).push_back(perm[k]);
    }
    const surrogate::TrainSummary s = surrogate::train(data::select_rows(d, fit), o);
    for (std::size_t r : held) {
      if (!d.stable[r]) continue;
      const double zh = s.model.predict_transformed(0, d.inputs[r].data());
      y.push_back(d.criterion[r]);
      y_hat.push_back(std::exp(zh));
      z.push_back(std::log(d.criterion[r]));
      z_hat.push_back(zh);
    }
  }
  return surrogate::fit_metrics(y, y_hat, z, z_hat);
}

struct Spread {
  double mean = 0, lo = INFINITY, hi = -INFINITY;
  void add(double v, std::size_t count) {
    mean += (v - mean) / static_cast<double>(count);
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
};

void usage() {
  std::printf(
      "surrogate_accuracy [--design adaptive|lhs|sobol|random] [--n 220] [--train-seeds 21-28]\n"
      "  [--sets 5001-5004] [--set-n 205] [--cv K] [--dir DIR] [--threads 1]\n"
      "  [--hidden 8,8,8] [--committee 10] [--restarts 2] [--trainer scg|lm] [--patience 600]\n"
      "  [--max-iterations 3000] [--weight-decay 0] [--log-inputs kvc:2e4,theta_ref_deg:0|none]\n"
      "  [--output-margin 0] [--validation-fraction 0.2] [--seed-offset 0] [--scaling-law]\n"
      "  [--disagreement W (adaptive designs: AdaptiveDesignOptions::disagreement_weight)]\n"
      "  [--distill N (the network asked for fitted to N patterns labelled by a default\n"
      "   committee trained first: surrogate/distill.hpp)]\n");
}

}  // namespace

int main(int argc, char** argv) try {
  std::string design = "adaptive", train_seeds_text = "21-28", sets_text = "5001-5004";
  std::size_t n = 220, set_n = 205;
  int cv = 0;
  fs::path dir = "surrogate_accuracy_work";
  surrogate::TrainOptions o;
  o.test_fraction = 0.0;
  o.threads = 1;  // the measurements share the machine; results do not depend on it
  unsigned seed_offset = 0;
  bool law = false;
  std::size_t distill_patterns = 0;
  double disagreement = surrogate::AdaptiveDesignOptions{}.disagreement_weight;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument(a + " needs a value");
      return argv[++i];
    };
    if (a == "--design")
      design = value();
    else if (a == "--n")
      n = std::stoul(value());
    else if (a == "--train-seeds")
      train_seeds_text = value();
    else if (a == "--sets")
      sets_text = value();
    else if (a == "--set-n")
      set_n = std::stoul(value());
    else if (a == "--cv")
      cv = std::stoi(value());
    else if (a == "--dir")
      dir = value();
    else if (a == "--threads")
      o.threads = static_cast<unsigned>(std::stoul(value()));
    else if (a == "--hidden")
      o.hidden = parse_sizes(value());
    else if (a == "--committee")
      o.committee = std::stoi(value());
    else if (a == "--restarts")
      o.restarts = std::stoi(value());
    else if (a == "--trainer")
      o.trainer = surrogate::parse_trainer(value());
    else if (a == "--patience")
      o.patience = std::stoi(value());
    else if (a == "--validation-fraction")
      o.validation_fraction = number(value());
    else if (a == "--max-iterations")
      o.max_iterations = std::stoi(value());
    else if (a == "--weight-decay")
      o.weight_decay = number(value());
    else if (a == "--log-inputs")
      o.log_offsets = parse_log_inputs(value());
    else if (a == "--output-margin")
      o.output_bound_margin = number(value());
    else if (a == "--scaling-law")
      law = true;
    else if (a == "--disagreement")
      disagreement = number(value());
    else if (a == "--distill")
      distill_patterns = std::stoul(value());
    else if (a == "--seed-offset")
      seed_offset = static_cast<unsigned>(std::stoul(value()));
    else {
      usage();
      return a == "--help" ? 0 : 2;
    }
  }
  o.validate();
  fs::create_directories(dir);
  const auto train_seeds = parse_seeds(train_seeds_text);
  const auto set_seeds = parse_seeds(sets_text);

  std::printf("surrogate_accuracy: %zu-pattern %s designs (disagreement weight %g), seeds %s; ", n,
              design.c_str(), disagreement, train_seeds_text.c_str());
  if (cv > 0) {
    std::printf("%d-fold cross-validation on each design\n", cv);
  } else {
    std::printf("scored on random sets of %zu, seeds %s\n", set_n, sets_text.c_str());
  }
  std::string hidden;
  for (int h : o.hidden) {
    if (!hidden.empty()) hidden += '-';
    hidden += std::to_string(h);
  }
  std::string logs;
  for (const auto& [name, off] : o.log_offsets) {
    if (!logs.empty()) logs += ',';
    logs += name + ":" + util::number_text(off);
  }
  std::printf(
      "network 5-%s-1 x %d committee, %d restarts, %s, patience %d, max_iterations %d, "
      "weight decay %g, log inputs %s, output margin %g, validation fraction %g (single network), "
      "seed offset %u, threads %u%s%s\n",
      hidden.c_str(), o.committee, o.restarts,
      std::string(surrogate::trainer_name(o.trainer)).c_str(), o.patience, o.max_iterations,
      o.weight_decay, logs.empty() ? "none" : logs.c_str(), o.output_bound_margin,
      o.validation_fraction, seed_offset, o.threads,
      law ? "; fitted on the mpid scaling law (--scaling-law)" : "",
      distill_patterns > 0 ? ("; distilled from a default committee on " +
                              std::to_string(distill_patterns) + " synthetic patterns")
                                 .c_str()
                           : "");

  std::vector<data::Dataset> sets;
  if (cv == 0) {
    for (auto s : set_seeds) {
      sets.push_back(fresh_set(dir, set_n, s));
      std::printf("set %llu: %zu patterns, %zu stable\n", static_cast<unsigned long long>(s),
                  sets.back().size(), sets.back().stable_count());
    }
  }

  std::vector<Spread> per_set_nmse(sets.size()), per_set_r(sets.size());
  Spread cell_nmse, cell_r, cv_nmse, cv_r;
  double train_time = 0;
  std::size_t cells = 0;
  std::printf("%-6s %-10s", "design", "train s");
  if (cv > 0) std::printf(" %-22s", "CV NMSE(log C) / r");
  for (auto s : set_seeds) {
    if (cv == 0)
      std::printf(" set %-6llu NMSE / r     flagged", static_cast<unsigned long long>(s));
  }
  std::printf("\n");
  for (std::size_t t = 0; t < train_seeds.size(); ++t) {
    const data::Dataset d = training_design(dir, design, n, train_seeds[t], disagreement);
    o.seed = 1 + seed_offset;
    std::printf("%-6llu", static_cast<unsigned long long>(train_seeds[t]));
    if (cv > 0) {
      const auto t0 = std::chrono::steady_clock::now();
      const surrogate::FitMetrics m = cross_validate(d, o, cv, train_seeds[t]);
      train_time += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      cv_nmse.add(m.nmse_log, t + 1);
      cv_r.add(m.r_log, t + 1);
      std::printf(" %-10.2f %.4f / %.4f\n", train_time / static_cast<double>(t + 1), m.nmse_log,
                  m.r_log);
      std::fflush(stdout);
      continue;
    }
    surrogate::DistillOptions distill;
    if (distill_patterns > 0) distill.patterns = distill_patterns;
    const surrogate::TrainSummary s =
        distill_patterns > 0 ? surrogate::distill(law ? scaled_by_law(d) : d, o, distill)
                             : surrogate::train(law ? scaled_by_law(d) : d, o);
    train_time += s.wall_time_s;
    std::printf(" %-10.2f", s.wall_time_s);
    for (std::size_t k = 0; k < sets.size(); ++k) {
      const surrogate::FitMetrics m =
          law ? evaluate_law(s.model, sets[k]) : surrogate::evaluate_fit(s.model, sets[k]);
      const surrogate::ClassMetrics c =
          surrogate::evaluate_classifier(s.model, law ? scaled_by_law(sets[k]) : sets[k]);
      per_set_nmse[k].add(m.nmse_log, t + 1);
      per_set_r[k].add(m.r_log, t + 1);
      ++cells;
      cell_nmse.add(m.nmse_log, cells);
      cell_r.add(m.r_log, cells);
      std::printf(" %.4f / %.4f   %zu/%zu %zu/%zu", m.nmse_log, m.r_log, c.unstable_flagged,
                  c.unstable, c.stable_flagged, c.stable);
    }
    std::printf("\n");
    std::fflush(stdout);
  }
  const double mean_time = train_time / static_cast<double>(train_seeds.size());
  if (cv > 0) {
    std::printf(
        "CV over %zu designs: NMSE(log C) mean %.4f (%.4f-%.4f), r mean %.4f (%.4f-%.4f); %.2f s a "
        "design\n",
        train_seeds.size(), cv_nmse.mean, cv_nmse.lo, cv_nmse.hi, cv_r.mean, cv_r.lo, cv_r.hi,
        mean_time);
    return 0;
  }
  Spread over_sets_nmse, over_sets_r;
  for (std::size_t k = 0; k < sets.size(); ++k) {
    std::printf("set %llu: mean over designs NMSE(log C) %.4f (%.4f-%.4f), r %.4f (%.4f-%.4f)\n",
                static_cast<unsigned long long>(set_seeds[k]), per_set_nmse[k].mean,
                per_set_nmse[k].lo, per_set_nmse[k].hi, per_set_r[k].mean, per_set_r[k].lo,
                per_set_r[k].hi);
    over_sets_nmse.add(per_set_nmse[k].mean, k + 1);
    over_sets_r.add(per_set_r[k].mean, k + 1);
  }
  std::printf(
      "RESULT %zu sets: NMSE(log C) mean %.4f, sets %.4f-%.4f, cells %.4f-%.4f; r mean %.4f, "
      "sets %.4f-%.4f, cells %.4f-%.4f; training %.2f s a design (%u threads)\n",
      sets.size(), over_sets_nmse.mean, over_sets_nmse.lo, over_sets_nmse.hi, cell_nmse.lo,
      cell_nmse.hi, over_sets_r.mean, over_sets_r.lo, over_sets_r.hi, cell_r.lo, cell_r.hi,
      mean_time, o.threads);
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "surrogate_accuracy: %s\n", e.what());
  return 1;
}
