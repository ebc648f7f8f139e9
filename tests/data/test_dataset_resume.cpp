// Data set generation: an interrupted run (rows missing anywhere, or stopped by the
// progress callback), resumed, gives exactly the file an uninterrupted run writes; a resume with
// other options is refused; the thread count does not change the result.
#include <flextune/data/generate.hpp>
#include <flextune/io/atomic_file.hpp>

#include "check.hpp"

#include <unistd.h>
#include <cmath>
#include <filesystem>
#include <stdexcept>

using namespace flextune::data;
namespace fs = std::filesystem;

int main() {
  const fs::path dir =
      fs::temp_directory_path() / ("flextune_resume_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);

  GenerateOptions o;
  o.n = 24;
  o.design = DesignKind::lhs;
  o.seed = 5;
  o.threads = 2;

  // Uninterrupted reference.
  o.out = dir / "full.csv";
  GenerateSummary full_summary;
  const Dataset full = generate(o, {}, &full_summary);
  CHECK(full.size() == 24);
  CHECK(full_summary.complete);
  CHECK(full_summary.computed_rows == 24);
  for (std::size_t i = 0; i < full.size(); ++i) {
    CHECK(full.index[i] == static_cast<std::int64_t>(i));
    CHECK(full.stable[i] ? std::isfinite(full.criterion[i]) : std::isinf(full.criterion[i]));
  }

  // The same in memory, on one thread: identical numbers.
  {
    GenerateOptions m = o;
    m.out.clear();
    m.threads = 1;
    const Dataset mem = generate(m);
    CHECK(mem.inputs == full.inputs);
    CHECK(mem.criterion == full.criterion);
  }

  // An interrupted run, made deterministic: the complete file with some rows removed, as
  // a checkpoint taken while the workers were busy leaves it (with several threads the
  // rows present need not be a prefix). Rows kept: indices not ≡ 1 (mod 3), 16 of 24.
  o.out = dir / "part.csv";
  {
    fs::copy_file(dir / "full.csv", o.out);
    fs::copy_file(sidecar_path(dir / "full.csv"), sidecar_path(o.out));
    Dataset holes = load_dataset(o.out);
    Dataset kept = holes;
    kept.inputs.clear();
    kept.criterion.clear();
    kept.stable.clear();
    kept.index.clear();
    for (std::size_t i = 0; i < holes.size(); ++i) {
      if (holes.index[i] % 3 == 1) continue;
      kept.inputs.push_back(holes.inputs[i]);
      kept.criterion.push_back(holes.criterion[i]);
      kept.stable.push_back(holes.stable[i]);
      kept.index.push_back(holes.index[i]);
    }
    save_dataset(kept, o.out);
    CHECK(load_dataset(o.out).missing_rows() == 8);
  }

  // Resume: only the missing rows are computed, each into its own design index, and the
  // file equals the reference byte for byte.
  GenerateSummary resume_summary;
  const Dataset resumed = generate(o, {}, &resume_summary);
  CHECK(resume_summary.resumed_rows == 16);
  CHECK(resume_summary.computed_rows == 8);
  CHECK(resume_summary.complete);
  CHECK(flextune::io::read_file(dir / "part.csv") == flextune::io::read_file(dir / "full.csv"));
  CHECK(resumed.criterion == full.criterion);
  CHECK(resumed.inputs == full.inputs);

  // Stopped by the progress callback: whatever number of rows the workers finished
  // before the stop (that depends on thread timing), the file holds exactly those, and a
  // resume computes exactly the rest into the reference file.
  {
    GenerateOptions s = o;
    s.out = dir / "stopped.csv";
    GenerateSummary stopped_summary;
    const Dataset stopped = generate(
        s, [](const Progress&) { return false; }, &stopped_summary);
    CHECK(stopped.size() >= 1);  // the first call comes after a finished row
    CHECK(stopped_summary.computed_rows == stopped.size());
    CHECK(stopped_summary.complete == (stopped.size() == 24));
    CHECK(load_dataset(s.out).size() == stopped.size());
    GenerateSummary rest;
    (void)generate(s, {}, &rest);
    CHECK(rest.resumed_rows == stopped.size());
    CHECK(rest.computed_rows == 24 - stopped.size());
    CHECK(flextune::io::read_file(s.out) == flextune::io::read_file(dir / "full.csv"));
  }

  // Resuming a complete file computes nothing.
  GenerateSummary again;
  (void)generate(o, {}, &again);
  CHECK(again.computed_rows == 0 && again.resumed_rows == 24);

  // Another seed (or design, or plant) on the same file is refused, naming the field.
  {
    GenerateOptions other = o;
    other.seed = 6;
    CHECK_THROWS_WITH(generate(other), "cannot resume: 'seed'");
    other = o;
    other.plant.hub_damping_N_m_s = 2.0;
    CHECK_THROWS_WITH(generate(other), "cannot resume: 'plant'");
  }
  // A CSV without sidecar is not overwritten.
  {
    GenerateOptions other = o;
    other.out = dir / "orphan.csv";
    flextune::io::write_file_atomically(other.out, "x\n1\n");
    CHECK_THROWS_WITH(generate(other), "exists without its sidecar");
  }
  // Bad options name the field.
  {
    GenerateOptions bad = o;
    bad.n = 0;
    CHECK_THROWS_WITH(generate(bad), "n = 0");
    bad = o;
    bad.law = "magic";
    CHECK_THROWS(generate(bad), std::invalid_argument);
  }
  fs::remove_all(dir);
  return flextune_test::report();
}
