// An unstable row records why the run ended (diverged, or the solver failed), in a
// `reason` column; files written before the column existed still load.
#include <flextune/data/generate.hpp>

#include "check.hpp"

#include <cmath>
#include <string>

using namespace flextune::data;

int main() {
  // Kvc far beyond the cliff: most runs diverge.
  GenerateOptions o;
  o.n = 4;
  o.seed = 1;
  o.threads = 1;
  o.domain.variables[4].lower = 4e6;
  o.domain.variables[4].upper = 5e6;
  const Dataset d = generate(o);
  CHECK(d.reason.size() == d.size());
  std::size_t unstable = 0;
  for (std::size_t r = 0; r < d.size(); ++r) {
    if (d.stable[r]) {
      CHECK(d.reason[r].empty());
    } else {
      ++unstable;
      CHECK(d.reason[r].rfind("diverged", 0) == 0);
    }
  }
  CHECK(unstable > 0);
  const std::string csv = format_dataset_csv(d);
  CHECK(csv.rfind("theta_ref_deg,payload_kg,kp,kd,kvc,criterion,stable,index,reason\n", 0) == 0);

  // A reason holding a comma keeps the CSV's field count (the format has no quoting).
  Dataset hand;
  hand.domain.variables = {{"a", 0.0, 1.0, ""}};
  hand.inputs = {{0.5}};
  hand.criterion = {INFINITY};
  hand.stable = {0};
  hand.reason = {"diverged: |delta| = 1, at t = 2 s"};
  CHECK(format_dataset_csv(hand) ==
        "a,criterion,stable,reason\n0.5,inf,0,diverged: |delta| = 1; at t = 2 s\n");

  // Old files, without the column: reasons unknown, empty.
  const Dataset old =
      parse_dataset("a,criterion,stable\n0.25,1,1\n0.75,inf,0\n", nullptr, "old.csv", {"a"});
  CHECK(old.reason.size() == 2 && old.reason[0].empty() && old.reason[1].empty());
  const Dataset with =
      parse_dataset("a,criterion,stable,reason\n0.25,1,1,\n0.75,inf,0,solver failure\n", nullptr,
                    "new.csv", {"a"});
  CHECK(with.reason.size() == 2 && with.reason[1] == "solver failure");
  return flextune_test::report();
}
