// The staged design around the stability cliff (surrogate/adaptive_design.hpp):
//  - it has n rows, the first stage an LHS, and its later stages find the cliff: a much
//    larger share of unstable or steep (top of the stable range) patterns than the LHS;
//  - it is deterministic: an interrupted run, resumed, gives exactly the uninterrupted
//    file, and a complete one resumes without computing anything;
//  - a weighted committee disagreement moves the choice to where the members disagree;
//  - bad options are refused by name.
#include <flextune/data/generate.hpp>
#include <flextune/io/atomic_file.hpp>
#include <flextune/surrogate/adaptive_design.hpp>

#include "check.hpp"

#include <unistd.h>
#include <cmath>
#include <filesystem>

using namespace flextune;
namespace fs = std::filesystem;

namespace {

// Rows that are unstable or within 4 e-folds of the largest stable log C in `rows`.
std::size_t near_cliff(const data::Dataset& d, std::size_t begin, std::size_t end, double top) {
  std::size_t count = 0;
  for (std::size_t i = begin; i < end; ++i) {
    if (!d.stable[i] || std::log(d.criterion[i]) > top - 4.0) ++count;
  }
  return count;
}

}  // namespace

int main() {
  const fs::path dir =
      fs::temp_directory_path() / ("flextune_adaptive_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);

  data::GenerateOptions o;
  o.n = 80;
  o.seed = 3;
  o.threads = 2;
  o.out = dir / "full.csv";
  surrogate::AdaptiveDesignOptions a;  // 44 LHS patterns, then two stages of 18

  data::GenerateSummary s;
  const data::Dataset full = surrogate::generate_adaptive(o, a, {}, &s);
  CHECK(full.size() == 80);
  CHECK(s.complete);
  CHECK(s.computed_rows == 80);
  for (std::size_t i = 0; i < full.size(); ++i) {
    CHECK(full.index[i] == static_cast<std::int64_t>(i));
  }
  CHECK(full.provenance.at("design") == "adaptive");
  CHECK(full.provenance.at("adaptive").at("rounds") == 2);

  // The first stage is the LHS of the same seed.
  {
    data::GenerateOptions lhs = o;
    lhs.n = 44;
    lhs.out.clear();
    const auto points = data::design_points(lhs);
    for (std::size_t i = 0; i < 44; ++i) CHECK(full.inputs[i] == points[i]);
  }

  // Later stages find the cliff.
  double top = -1e300;
  for (std::size_t i = 0; i < 80; ++i) {
    if (full.stable[i]) top = std::max(top, std::log(full.criterion[i]));
  }
  const double share_lhs = static_cast<double>(near_cliff(full, 0, 44, top)) / 44.0;
  const double share_chosen = static_cast<double>(near_cliff(full, 44, 80, top)) / 36.0;
  std::fprintf(stderr, "near the cliff: LHS stage %.2f, chosen stages %.2f\n", share_lhs,
               share_chosen);
  CHECK(share_chosen >= 0.4);
  CHECK(share_chosen >= 3.0 * share_lhs);

  // A complete file resumes without computing.
  {
    data::GenerateSummary again;
    const data::Dataset d = surrogate::generate_adaptive(o, a, {}, &again);
    CHECK(again.computed_rows == 0);
    CHECK(d.inputs == full.inputs);
    CHECK(d.criterion == full.criterion);
  }

  // Interrupted in the last stage, then resumed: the same file. Made deterministic: the
  // complete file without the last stage's rows 70..79 (where a stop at 70 done rows
  // would leave it, if no worker had finished another row in the meantime).
  {
    data::GenerateOptions p = o;
    p.out = dir / "part.csv";
    fs::copy_file(o.out, p.out);
    fs::copy_file(data::sidecar_path(o.out), data::sidecar_path(p.out));
    data::Dataset d = data::load_dataset(p.out);
    d.inputs.resize(70);
    d.criterion.resize(70);
    d.stable.resize(70);
    d.index.resize(70);
    d.reason.resize(70);
    data::save_dataset(d, p.out);
    data::GenerateSummary resumed;
    const data::Dataset r = surrogate::generate_adaptive(p, a, {}, &resumed);
    CHECK(resumed.complete);
    CHECK(resumed.computed_rows == 10);
    CHECK(r.inputs == full.inputs);
    CHECK(r.criterion == full.criterion);
    CHECK(r.stable == full.stable);
    CHECK(flextune::io::read_file(p.out) == flextune::io::read_file(o.out));
  }
  // Stopped by the progress callback in the last stage: however many rows were done by
  // then (thread timing), the resume completes the same file.
  {
    data::GenerateOptions p = o;
    p.out = dir / "stopped.csv";
    data::GenerateSummary part;
    (void)surrogate::generate_adaptive(
        p, a, [](const data::Progress& q) { return q.done < 70; }, &part);
    data::GenerateSummary resumed;
    const data::Dataset r = surrogate::generate_adaptive(p, a, {}, &resumed);
    CHECK(resumed.complete);
    CHECK(r.inputs == full.inputs);
    CHECK(r.criterion == full.criterion);
    CHECK(flextune::io::read_file(p.out) == flextune::io::read_file(o.out));
  }

  // The committee's disagreement, when weighted, pulls the choice to where the screening
  // members disagree most on log C (the spread is computed here from the members).
  {
    surrogate::TrainOptions screening = surrogate::AdaptiveDesignOptions::default_screening();
    screening.threads = 2;
    const surrogate::Model m = surrogate::train(full, screening).model;
    const auto spread = [&](const std::vector<double>& x) {
      const surrogate::Output& c = m.outputs().front();
      std::vector<double> u(m.input_count());
      m.scale_inputs(x.data(), u.data());
      std::vector<double> z;
      for (const auto& member : c.committee) {
        z.push_back(c.scaling.mean + c.scaling.std * member.evaluate(u.data(), nullptr));
      }
      double mean = 0, var = 0;
      for (double v : z) mean += v / static_cast<double>(z.size());
      for (double v : z) var += (v - mean) * (v - mean) / static_cast<double>(z.size());
      return std::sqrt(var);
    };
    std::vector<std::vector<double>> candidates;
    for (const auto& u : data::unit_design(data::DesignKind::sobol, 400, 5, 9)) {
      candidates.push_back(o.domain.from_unit(u));
    }
    const auto mean_spread = [&](double weight) {
      double sum = 0;
      const auto chosen =
          surrogate::choose_points(m, candidates, full.inputs, o.domain, top, 10, weight);
      for (std::size_t c : chosen) sum += spread(candidates[c]) / 10.0;
      return sum;
    };
    const double without = mean_spread(0.0), with = mean_spread(100.0);
    std::fprintf(stderr, "committee spread of the chosen points: weight 0 %.3f, 100 %.3f\n",
                 without, with);
    CHECK(with > 1.5 * without);
    // Absent when 0, so the files made before the option existed still resume.
    surrogate::AdaptiveDesignOptions unweighted = a;
    unweighted.disagreement_weight = 0;
    CHECK(!unweighted.to_json().contains("disagreement_weight"));
    surrogate::AdaptiveDesignOptions weighted = a;
    weighted.disagreement_weight = 2;
    CHECK(weighted.to_json().at("disagreement_weight") == 2.0);
  }

  // Another recipe does not resume this file.
  {
    surrogate::AdaptiveDesignOptions other = a;
    other.rounds = 3;
    CHECK_THROWS_WITH(surrogate::generate_adaptive(o, other), "cannot resume: 'adaptive'");
  }

  // Bad options.
  {
    surrogate::AdaptiveDesignOptions bad = a;
    bad.initial_fraction = 0;
    CHECK_THROWS_WITH(bad.validate(), "initial_fraction = 0: must be in (0, 1]");
    bad = a;
    bad.rounds = 0;
    CHECK_THROWS_WITH(bad.validate(), "rounds = 0: must be >= 1");
    bad = a;
    bad.screening.committee = 0;
    CHECK_THROWS_WITH(bad.validate(), "screening: invalid training option committee = 0");
    bad = a;
    bad.disagreement_weight = -1;
    CHECK_THROWS_WITH(bad.validate(), "disagreement_weight = -1: must be finite and >= 0");
  }

  fs::remove_all(dir);
  return flextune_test::report();
}
