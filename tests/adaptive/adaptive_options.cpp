// The adaptive run's options: the sample count is bounded and computed without overflow,
// and a forced case must fit the plant's relative degree.
#include <flextune/adaptive/adaptive_pid.hpp>
#include <flextune/adaptive/assumptions.hpp>
#include <flextune/adaptive/files.hpp>

#include "check.hpp"

#include <filesystem>

namespace fa = flextune::adaptive;
namespace fs = std::filesystem;

int main() {
  fa::AdaptiveOptions o;
  CHECK_THROWS_WITH(o.validate(), "<no exception>");  // defaults: 10 000 samples
  o.t_final_s = 1e6;  // 1e8 samples of about 1 kB: the run that took 1 GB in 10 s
  CHECK_THROWS_WITH(o.validate(), "= 100000000 samples: more than max_samples = 200000");
  o = {};
  o.t_final_s = 1e308;  // t / dt overflowed the step count: "stable, t_end 0 s, 0 steps"
  CHECK_THROWS_WITH(o.validate(), "samples: more than max_samples = 200000");
  o = {};
  o.sample_interval_s = 1e-20;
  CHECK_THROWS_WITH(o.validate(), "= 1e+22 samples: more than max_samples");
  o = {};
  o.t_final_s = 2000.0;  // exactly the cap
  CHECK_THROWS_WITH(o.validate(), "<no exception>");
  o.max_samples = 199'999;
  CHECK_THROWS_WITH(o.validate(), "more than max_samples = 199999");

  const fs::path dir = fs::path(FLEXTUNE_SOURCE_DIR) / "examples" / "adaptive";
  const fa::LinearPlant case_a = fa::read_plant_file(dir / "case_a_plant.json");
  const fa::ReferenceModel ref_a = fa::read_reference_file(dir / "case_a_reference.json");
  const fa::LinearPlant case_b = fa::read_plant_file(dir / "case_b_plant.json");
  // Case B forced on CB = 0: refused (it reported "stable" with a final error of 4.65).
  fa::AdaptiveOptions forced;
  forced.t_final_s = 1.0;
  forced.forced_case = fa::ControlCase::B;
  CHECK_THROWS_WITH(fa::simulate_adaptive(case_a, ref_a, {}, forced),
                    "case B forced on a plant with CB = ");
  CHECK_THROWS_WITH(fa::check_forced_case(case_b, fa::ControlCase::B), "<no exception>");
  // Case A on CB != 0 stays allowed (the law uses the measured rate; adaptive_case_b).
  CHECK_THROWS_WITH(fa::check_forced_case(case_b, fa::ControlCase::A), "<no exception>");
  // Relative degree three: CB = CAB = 0.
  fa::LinearPlant chain;
  chain.A = Eigen::MatrixXd::Zero(3, 3);
  chain.A(0, 1) = chain.A(1, 2) = 1.0;
  chain.B = Eigen::MatrixXd::Zero(3, 1);
  chain.B(2, 0) = 1.0;
  chain.C = Eigen::MatrixXd::Zero(1, 3);
  chain.C(0, 0) = 1.0;
  CHECK_THROWS_WITH(fa::check_forced_case(chain, fa::ControlCase::A),
                    "case A forced on a plant with CB = 0 and CAB = ");
  return flextune_test::report();
}
