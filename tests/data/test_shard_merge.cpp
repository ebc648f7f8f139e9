// Job arrays in the library: parts computed separately (one of them interrupted and
// resumed) and merged give byte for byte the CSV and sidecar of the unsharded run; a part's
// resume keeps to its indices; merges of parts that do not make one whole are refused,
// naming the file, its shard and the rule; no input is changed by a refused merge.
#include <flextune/data/generate.hpp>
#include <flextune/data/merge.hpp>
#include <flextune/io/atomic_file.hpp>

#include "check.hpp"

#include <unistd.h>
#include <filesystem>
#include <stdexcept>

using namespace flextune::data;
namespace fs = std::filesystem;

namespace {

std::string text(const fs::path& p) {
  return flextune::io::read_file(p);
}

}  // namespace

int main() {
  const fs::path dir = fs::temp_directory_path() / ("flextune_shard_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);

  GenerateOptions o;
  o.n = 23;  // not a multiple of 3: parts of 7, 8, 8
  o.seed = 11;
  o.threads = 2;
  o.out = dir / "whole.csv";
  (void)generate(o);

  std::vector<fs::path> parts;
  for (std::size_t i = 1; i <= 3; ++i) {
    GenerateOptions s = o;
    s.shard = {i, 3};
    s.out = dir / ("part" + std::to_string(i) + ".csv");
    GenerateSummary summary;
    const Dataset d = generate(s, {}, &summary);
    CHECK(d.size() == (i == 1 ? 7u : 8u));
    CHECK(summary.complete);
    if (i == 2) {
      // Part 2 as an interrupted run leaves it (deterministically: rows removed), then
      // resumed: only its missing rows are computed.
      Dataset kept = d;
      kept.inputs.clear();
      kept.criterion.clear();
      kept.stable.clear();
      kept.index.clear();
      kept.reason.clear();
      for (std::size_t r = 0; r < d.size(); ++r) {
        if (d.index[r] % 3 == 1) continue;  // 7, 10, 13
        kept.inputs.push_back(d.inputs[r]);
        kept.criterion.push_back(d.criterion[r]);
        kept.stable.push_back(d.stable[r]);
        kept.index.push_back(d.index[r]);
        kept.reason.push_back(d.reason[r]);
      }
      save_dataset(kept, s.out);
      CHECK(load_dataset(s.out).missing_rows() == 3);
      (void)generate(s, {}, &summary);
      CHECK(summary.resumed_rows == 5);
      CHECK(summary.computed_rows == 3);
    }
    parts.push_back(s.out);
  }
  // The part's sidecar records it.
  const Dataset p2 = load_dataset(parts[1]);
  CHECK(p2.provenance["shard"]["index"] == 2 && p2.provenance["shard"]["count"] == 3);
  CHECK(p2.provenance["shard"]["first_index"] == 7 && p2.provenance["shard"]["end_index"] == 15);
  CHECK(p2.index.front() == 7 && p2.index.back() == 14);
  CHECK(p2.missing_rows() == 0);

  // Merged in any order: the unsharded run's files, byte for byte.
  MergeOptions m;
  m.parts = {parts[2], parts[0], parts[1]};
  m.out = dir / "merged.csv";
  const MergeSummary ms = merge(m);
  CHECK(ms.parts == 3 && ms.rows == 23);
  CHECK(text(m.out) == text(o.out));
  CHECK(text(sidecar_path(m.out)) == text(sidecar_path(o.out)));
  // The whole file resumes as a whole run: nothing to compute.
  {
    GenerateOptions w = o;
    w.out = m.out;
    GenerateSummary s;
    (void)generate(w, {}, &s);
    CHECK(s.resumed_rows == 23 && s.computed_rows == 0);
  }
  // Rerunning the same merge replaces its own result; any other file at --out stays.
  CHECK(merge(m).rows == 23);
  flextune::io::write_file_atomically(dir / "other.csv", "precious\n");
  m.out = dir / "other.csv";
  CHECK_THROWS_WITH(merge(m), "is not this merge's result");
  CHECK(text(dir / "other.csv") == "precious\n");

  const std::string before = text(parts[0]);
  m.out = dir / "bad.csv";
  // Overlap: a part twice.
  m.parts = {parts[0], parts[1], parts[1]};
  CHECK_THROWS_WITH(merge(m), "part2.csv (shard 2/3): overlaps");
  // Missing: part 3 not given.
  m.parts = {parts[0], parts[1]};
  CHECK_THROWS_WITH(merge(m), "shard 3/3 missing");
  // Not a part: the whole file.
  m.parts = {parts[0], parts[1], o.out};
  CHECK_THROWS_WITH(merge(m), "whole.csv: not a part of a sharded run");
  // Another recipe: part 3 of another seed, named with the field.
  {
    GenerateOptions s = o;
    s.seed = 12;
    s.shard = {3, 3};
    s.out = dir / "seed12_part3.csv";
    (void)generate(s);
    m.parts = {parts[0], parts[1], s.out};
    CHECK_THROWS_WITH(merge(m), "seed12_part3.csv (shard 3/3): another recipe than");
    CHECK_THROWS_WITH(merge(m), "'seed' is 12 there but 11");
  }
  // Another count: part 2 of 2.
  {
    GenerateOptions s = o;
    s.shard = {2, 2};
    s.out = dir / "half2.csv";
    (void)generate(s);
    m.parts = {parts[0], s.out};
    CHECK_THROWS_WITH(merge(m), "half2.csv (shard 2/2): a part of 2 but");
  }
  // Incomplete: part 1 with a row removed.
  {
    fs::copy_file(parts[0], dir / "cut.csv");
    fs::copy_file(sidecar_path(parts[0]), sidecar_path(dir / "cut.csv"));
    Dataset cut = load_dataset(dir / "cut.csv");
    cut.inputs.pop_back();
    cut.criterion.pop_back();
    cut.stable.pop_back();
    cut.index.pop_back();
    cut.reason.pop_back();
    save_dataset(cut, dir / "cut.csv");
    m.parts = {dir / "cut.csv", parts[1], parts[2]};
    CHECK_THROWS_WITH(merge(m), "cut.csv (shard 1/3): incomplete: 6 of its 7 rows");
  }
  // Output is an input: refused before anything is read or written.
  m.parts = {parts[0], parts[1], parts[2]};
  m.out = parts[0];
  CHECK_THROWS_WITH(merge(m), "--out");
  CHECK(!fs::exists(dir / "bad.csv"));
  CHECK(text(parts[0]) == before);

  // A part's resume refuses rows outside it (a whole file renamed to a part's name).
  {
    GenerateOptions s = o;
    s.shard = {1, 3};
    s.out = dir / "renamed.csv";
    fs::copy_file(o.out, s.out);
    fs::copy_file(sidecar_path(o.out), sidecar_path(s.out));
    CHECK_THROWS_WITH(generate(s), "'shard' is null there");
  }
  // A staged design cannot be split.
  {
    GenerateOptions s = o;
    s.shard = {1, 3};
    s.out.clear();
    CHECK_THROWS_WITH(evaluate_points(s, design_points(o), generation_provenance(s), true),
                      "cannot be split into parts");
  }
  fs::remove_all(dir);
  return flextune_test::report();
}
