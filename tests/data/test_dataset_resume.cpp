// Data set generation: an interrupted run, resumed, gives exactly the file an
// uninterrupted run writes; a resume with other options is refused; the thread count
// does not change the result.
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

  // "Interrupt" after 10 patterns (the callback stops the run, as a Ctrl-C between
  // checkpoints would lose at most the rows since the last one).
  o.out = dir / "part.csv";
  GenerateSummary part_summary;
  std::size_t calls = 0;
  const Dataset part = generate(
      o, [&](const Progress& p) { return ++calls < 10 && p.done < p.total; }, &part_summary);
  CHECK(!part_summary.complete);
  CHECK(part.size() >= 10 && part.size() < 24);
  const Dataset on_disk = load_dataset(o.out);
  CHECK(on_disk.size() == part.size());
  CHECK(on_disk.missing_rows() == 24 - part.size());

  // Resume: only the missing rows are computed, and the file equals the reference.
  GenerateSummary resume_summary;
  const Dataset resumed = generate(o, {}, &resume_summary);
  CHECK(resume_summary.resumed_rows == part.size());
  CHECK(resume_summary.computed_rows == 24 - part.size());
  CHECK(resume_summary.complete);
  CHECK(flextune::io::read_file(dir / "part.csv") == flextune::io::read_file(dir / "full.csv"));
  CHECK(resumed.criterion == full.criterion);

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
