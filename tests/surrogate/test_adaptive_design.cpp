// The staged design around the stability cliff (surrogate/adaptive_design.hpp):
//  - it has n rows, the first stage an LHS, and its later stages find the cliff: a much
//    larger share of unstable or steep (top of the stable range) patterns than the LHS;
//  - it is deterministic: an interrupted run, resumed, gives exactly the uninterrupted
//    file, and a complete one resumes without computing anything;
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
  }

  fs::remove_all(dir);
  return flextune_test::report();
}
