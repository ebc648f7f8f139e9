// Faults of a single evaluation in a data set (GenerateOptions::eval_time_limit_s, retries,
// retry_failed): a run past its wall-clock limit is a *failed* row — criterion nan, stable 0,
// reason "failed: wall-clock limit ..." —, neither stable nor unstable; it survives a save
// and a load, is never a training pattern, is counted in the summary, is re-run `retries`
// times, and a resume keeps it unless retry_failed, when it alone is computed again (the
// saved rows that did not fail never are).
//
// No thread timing: the oracle's limit is 1 ns, passed at its first check whatever the
// load; the hang is an injected evaluation that never ends on its own but checks the
// deadline (the library's sim::Deadline, as the integrators do), so it fails at its limit;
// the retry is an evaluation that fails on its first attempt at each point.
#include <flextune/data/generate.hpp>
#include <flextune/io/atomic_file.hpp>
#include <flextune/sim/deadline.hpp>
#include <flextune/surrogate/train.hpp>

#include "check.hpp"

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

using namespace flextune::data;
namespace fs = std::filesystem;

namespace {

bool starts_with(const std::string& s, std::string_view prefix) {
  return s.rfind(prefix, 0) == 0;
}

// An evaluation that hangs: it never returns on its own, only when its deadline passes.
std::vector<PatternResult> hanging(const GenerateOptions& o,
                                   const std::vector<std::vector<double>>& points) {
  std::vector<PatternResult> out;
  for (std::size_t k = 0; k < points.size(); ++k) {
    flextune::sim::Deadline deadline(o.eval_time_limit_s);
    double t = 0;
    while (!deadline.passed()) t += 1e-6;  // "simulated time" creeps on
    PatternResult r;
    r.failed = true;
    r.criterion = std::nan("");
    r.reason = std::string(kFailedPrefix) + deadline.reason(1.0, o.t_final_s);
    (void)t;
    out.push_back(std::move(r));
  }
  return out;
}

// Fails the first attempt at each point, then evaluates it with the oracle.
struct FailsOnce {
  std::mutex mutex;
  std::map<std::vector<double>, int> attempts;
  std::vector<PatternResult> operator()(const GenerateOptions& o,
                                        const std::vector<std::vector<double>>& points) {
    std::vector<PatternResult> out;
    for (const auto& x : points) {
      int n;
      {
        std::lock_guard<std::mutex> lock(mutex);
        n = ++attempts[x];
      }
      if (n == 1) {
        PatternResult r;
        r.failed = true;
        r.criterion = std::nan("");
        r.reason = std::string(kFailedPrefix) + "first attempt";
        out.push_back(r);
      } else {
        out.push_back(evaluate_chunk(o, {x}).at(0));
      }
    }
    return out;
  }
};

void check_all_failed(const Dataset& d, const std::string& reason_start) {
  for (std::size_t r = 0; r < d.size(); ++r) {
    CHECK(d.failed(r));
    CHECK(d.stable[r] == 0 && std::isnan(d.criterion[r]));
    CHECK(starts_with(d.reason[r], reason_start));
  }
}

}  // namespace

int main() {
  const fs::path dir =
      fs::temp_directory_path() / ("flextune_eval_failures_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);

  GenerateOptions base;
  base.n = 10;
  base.seed = 3;
  base.threads = 2;

  // The reference: no limit, every row a result.
  GenerateOptions ref = base;
  ref.out = dir / "ref.csv";
  const Dataset reference = generate(ref);
  CHECK(reference.failed_count() == 0);

  // The real oracle past a 1 ns limit: every row failed, with the limit in its reason.
  GenerateOptions tight = base;
  tight.eval_time_limit_s = 1e-9;
  tight.out = dir / "tight.csv";
  GenerateSummary s;
  const Dataset failed = generate(tight, {}, &s);
  CHECK(failed.size() == 10 && failed.failed_count() == 10 && failed.unstable_count() == 0);
  CHECK(s.failed_rows == 10 && s.computed_rows == 10 && s.complete);
  check_all_failed(failed, "failed: wall-clock limit 1e-09 s exceeded at t = ");
  std::printf("a failed row's reason: %s\n", failed.reason[0].c_str());
  // Saved and read back as failed (nan, 0, the reason).
  const std::string csv = flextune::io::read_file(tight.out);
  CHECK(csv.find(",nan,0,0,failed: wall-clock limit 1e-09 s exceeded at t = ") !=
        std::string::npos);
  const Dataset loaded = load_dataset(tight.out);
  CHECK(loaded.failed_count() == 10);
  check_all_failed(loaded, "failed: wall-clock limit");
  // Never a training pattern: the trainers see none of these rows.
  CHECK(without_failed(loaded).size() == 0);
  CHECK_THROWS_WITH(flextune::surrogate::train(loaded, {}), "every row is a failed evaluation");

  // Retried: still failed, the attempts counted in the reason.
  GenerateOptions retried = tight;
  retried.out.clear();
  retried.retries = 2;
  check_all_failed(generate(retried), "failed: wall-clock limit");
  CHECK(generate(retried).reason[3].find("(3 attempts)") != std::string::npos);

  // A resume keeps the failed rows (saved rows are not recomputed) ...
  GenerateOptions resume = base;
  resume.out = tight.out;
  GenerateSummary rs;
  const Dataset kept = generate(resume, {}, &rs);
  CHECK(rs.resumed_rows == 10 && rs.computed_rows == 0 && rs.failed_rows == 10);
  CHECK(kept.failed_count() == 10);
  // ... unless asked: then the failed rows, and only they, are computed again, and the file
  // is the one a run without failures writes.
  resume.retry_failed = true;
  const Dataset again = generate(resume, {}, &rs);
  CHECK(rs.resumed_rows == 0 && rs.computed_rows == 10 && rs.retried_rows == 10);
  CHECK(rs.failed_rows == 0 && again.failed_count() == 0);
  CHECK(flextune::io::read_file(resume.out) == flextune::io::read_file(ref.out));

  // A mix: a hanging evaluation for the first half of the design (its own limit, 20 ms,
  // ends it), then a resume with the oracle and retry_failed: the saved rows that did not
  // fail stay, only the failed ones are computed.
  GenerateOptions half = base;
  half.out = dir / "mix.csv";
  half.eval_time_limit_s = 0.02;
  half.threads = 1;
  half.evaluator = [](const GenerateOptions& o, const std::vector<std::vector<double>>& x) {
    // Kvc below the domain's middle hangs; the rest is the oracle's.
    // The oracle's rows without the limit: this test must not hang on the machine's load.
    GenerateOptions unlimited = o;
    unlimited.eval_time_limit_s = std::numeric_limits<double>::infinity();
    std::vector<PatternResult> out;
    for (const auto& p : x) {
      out.push_back(p[4] < 5e5 ? hanging(o, {p}).at(0) : evaluate_chunk(unlimited, {p}).at(0));
    }
    return out;
  };
  const Dataset mix = generate(half, {}, &s);
  std::size_t hung = 0;
  for (std::size_t r = 0; r < mix.size(); ++r) {
    const bool low = mix.inputs[r][4] < 5e5;
    hung += low ? 1 : 0;
    CHECK(mix.failed(r) == low);
    if (low) CHECK(starts_with(mix.reason[r], "failed: wall-clock limit 0.02 s exceeded"));
  }
  CHECK(hung > 0 && hung < mix.size() && s.failed_rows == hung);
  GenerateOptions finish = base;
  finish.out = half.out;
  finish.retry_failed = true;
  const Dataset fixed = generate(finish, {}, &rs);
  CHECK(rs.resumed_rows == mix.size() - hung && rs.computed_rows == hung);
  CHECK(rs.retried_rows == hung && fixed.failed_count() == 0);
  CHECK(flextune::io::read_file(finish.out) == flextune::io::read_file(ref.out));

  // Retries: an evaluation that fails once at each point succeeds on its retry, so no row
  // fails and the rows are the oracle's; without retries every row fails.
  FailsOnce once;
  GenerateOptions flaky = base;
  flaky.evaluator = [&once](const GenerateOptions& o, const std::vector<std::vector<double>>& x) {
    return once(o, x);
  };
  flaky.retries = 1;
  const Dataset recovered = generate(flaky);
  CHECK(recovered.failed_count() == 0);
  CHECK(format_dataset_csv(recovered) == format_dataset_csv(reference));
  FailsOnce once_more;
  flaky.evaluator = [&once_more](const GenerateOptions& o,
                                 const std::vector<std::vector<double>>& x) {
    return once_more(o, x);
  };
  flaky.retries = 0;
  CHECK(generate(flaky).failed_count() == 10);

  // Misuse.
  GenerateOptions bad = base;
  bad.eval_time_limit_s = 0;
  CHECK_THROWS_WITH(generate(bad), "eval_time_limit_s = 0: must be > 0");
  bad = base;
  bad.retries = 101;
  CHECK_THROWS_WITH(generate(bad), "retries = 101: at most 100");
  // A file whose nan criterion has no failure reason is refused.
  CHECK_THROWS_WITH(parse_dataset("a,criterion,stable,reason\n0.5,nan,0,diverged\n0.7,1,1,\n",
                                  nullptr, "x.csv", {"a"}),
                    "'nan' marks a failed evaluation");

  fs::remove_all(dir);
  return flextune_test::report();
}
