// Case A on the shipped open-loop-unstable 4-state example (sinusoid tracking with unknown
// constant disturbances, default gains): the tracking error keeps shrinking and the
// adjustable gains stay bounded.
#include <flextune/adaptive/adaptive_pid.hpp>
#include <flextune/adaptive/files.hpp>

#include "check.hpp"

#include <cstdio>
#include <filesystem>

namespace fa = flextune::adaptive;
namespace fs = std::filesystem;

int main() {
  const fs::path dir = fs::path(FLEXTUNE_SOURCE_DIR) / "examples" / "adaptive";
  const fa::LinearPlant plant = fa::read_plant_file(dir / "case_a_plant.json");
  const fa::ReferenceModel reference = fa::read_reference_file(dir / "case_a_reference.json");
  const double amplitude = 1.0;  // both reference sinusoids have amplitude 1

  fa::AdaptiveOptions options;
  options.t_final_s = 25.0;
  const fa::AdaptiveResult short_run = fa::simulate_adaptive(plant, reference, {}, options);
  options.t_final_s = 100.0;
  const fa::AdaptiveResult long_run = fa::simulate_adaptive(plant, reference, {}, options);
  std::fprintf(stderr, "25 s: %s\n100 s: %s\n", short_run.BriefReport().c_str(),
               long_run.BriefReport().c_str());

  CHECK(short_run.stable && long_run.stable);
  CHECK(short_run.control_case == fa::ControlCase::A && !short_run.case_forced);
  // Four times longer: max |e_y| over the last 10 % at least halves …
  CHECK(long_run.max_abs_error_last_10pct <= 0.5 * short_run.max_abs_error_last_10pct);
  // … and is below 5 % of the reference amplitude at 100 s.
  CHECK(long_run.max_abs_error_last_10pct < 0.05 * amplitude);
  // The two runs share their first 25 s (same initial value problem).
  CHECK_NEAR(long_run.trajectory.y[2500](0), short_run.trajectory.y.back()(0), 1e-5, 1e-7);

  // Bounded gains: the largest norm reached in [50, 100] s is no larger than in [0, 50] s
  // (plus a margin), and all stay at a moderate size.
  std::array<double, 4> first{}, second{};
  const auto& tr = long_run.trajectory;
  for (std::size_t k = 0; k < tr.size(); ++k) {
    const auto n = tr.gains[k].norms();
    for (int g = 0; g < 4; ++g) {
      auto& slot = tr.t_s[k] <= 50.0 ? first[g] : second[g];
      slot = std::max(slot, n[g]);
    }
  }
  for (int g = 0; g < 4; ++g) {
    std::fprintf(stderr, "%s: max norm %.4g in [0, 50] s, %.4g in [50, 100] s\n", fa::kGainNames[g],
                 first[g], second[g]);
    CHECK(second[g] <= 1.05 * first[g]);
    CHECK(long_run.max_gain_norms[g] < 100.0);
  }

  // Divergence is a result, not an exception: Case A forced on a plant whose CAB is
  // negative (the adaptation then pushes the wrong way).
  {
    fa::LinearPlant wrong = plant;
    wrong.B = -plant.B;
    fa::AdaptiveOptions o;
    o.t_final_s = 100.0;
    o.max_abs_error = 10.0;
    o.max_gain_norm = 1e4;
    o.integrator.max_steps = 20000;  // finite-time escape: the solver would grind on
    o.forced_case = fa::ControlCase::A;
    const fa::AdaptiveResult r = fa::simulate_adaptive(wrong, reference, {}, o);
    std::fprintf(stderr, "wrong sign: %s\n", r.BriefReport().c_str());
    CHECK(!r.stable);
    CHECK(r.reason.find("diverged") != std::string::npos ||
          r.reason.find("solver failure") != std::string::npos);
    CHECK(r.t_end_s < 100.0);
    CHECK(std::isinf(r.max_abs_error_last_10pct));
  }
  return flextune_test::report();
}
