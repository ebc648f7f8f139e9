// The shipped arm examples (examples/adaptive/arm_*.json) are generated from the library:
//   adaptive_arm_examples --write <examples/adaptive>
// writes them (default ArmParams, N = 2); without arguments this test checks that the
// committed files still equal what the library builds, so they cannot drift from the plant.
#include <flextune/adaptive/arm_adaptive.hpp>
#include <flextune/adaptive/files.hpp>
#include <flextune/io/json_file.hpp>

#include "check.hpp"

#include <cmath>
#include <cstring>
#include <filesystem>

namespace fa = flextune::adaptive;
namespace fs = std::filesystem;

namespace {

constexpr double kThetaRefRad = 24.0 * 3.14159265358979323846 / 180.0;

struct Example {
  const char* file;
  nlohmann::json json;
};

std::vector<Example> examples() {
  const flextune::plant::ArmModel arm = flextune::plant::build_arm({});
  nlohmann::json theta = fa::plant_to_json(fa::arm_linear_plant(arm, fa::ArmOutput::joint_angle));
  theta["description"] =
      "Default lab arm (DESIGN 1, N = 2, Mt = 0.5 kg) as a linear plant, state [theta, q1, q2, "
      "theta_dot, q1_dot, q2_dot], input u (V), output theta (rad): collocated, Case A";
  nlohmann::json tip = fa::plant_to_json(fa::arm_linear_plant(arm, fa::ArmOutput::tip_position));
  tip["description"] =
      "Default lab arm with the tip position L theta + phi(1)^T q (m) as output: non-minimum "
      "phase, the checker must reject it";
  nlohmann::json ref = fa::reference_to_json(fa::smooth_step_reference(kThetaRefRad, 0.5));
  ref["description"] =
      "Smooth step to 24 deg: critically damped second-order filter, time constant 0.5 s";
  nlohmann::json gains = fa::gains_to_json(fa::default_arm_gains());
  gains["description"] =
      "Adaptive gains for the arm with output theta (fa::default_arm_gains): K_P0 = gamma_I H2 = "
      "400 V/rad, K_I0 = gamma_I H1 = 800 V/(rad s), all Gammas 1e4";
  return {{"arm_theta_plant.json", theta},
          {"arm_tip_plant.json", tip},
          {"arm_reference.json", ref},
          {"arm_gains.json", gains}};
}

// Numbers compare with a relative tolerance (the files hold 17 significant digits, but a
// different libm may round the mode shapes differently in the last place).
bool same(const nlohmann::json& a, const nlohmann::json& b) {
  if (a.is_number() && b.is_number()) {
    const double x = a.get<double>(), y = b.get<double>();
    return std::fabs(x - y) <= 1e-12 * std::max({1.0, std::fabs(x), std::fabs(y)});
  }
  if (a.type() != b.type() || a.size() != b.size()) return false;
  if (a.is_object()) {
    for (const auto& item : a.items()) {
      if (!b.contains(item.key()) || !same(item.value(), b.at(item.key()))) return false;
    }
    return true;
  }
  if (a.is_array()) {
    for (std::size_t i = 0; i < a.size(); ++i) {
      if (!same(a[i], b[i])) return false;
    }
    return true;
  }
  return a == b;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 3 && std::strcmp(argv[1], "--write") == 0) {
    for (const Example& e : examples()) {
      flextune::io::write_json_file(fs::path(argv[2]) / e.file, e.json);
    }
    return 0;
  }
  const fs::path dir = fs::path(FLEXTUNE_SOURCE_DIR) / "examples" / "adaptive";
  for (const Example& e : examples()) {
    const nlohmann::json shipped = flextune::io::read_json_file(dir / e.file);
    CHECK(same(shipped, e.json));
    if (!same(shipped, e.json)) std::fprintf(stderr, "  %s differs from the library\n", e.file);
  }
  // The shipped files parse as what they claim to be.
  CHECK(fa::read_plant_file(dir / "arm_theta_plant.json").states() == 6);
  CHECK(fa::read_plant_file(dir / "arm_tip_plant.json").outputs() == 1);
  CHECK(fa::read_reference_file(dir / "arm_reference.json").states() == 2);
  const fa::AdaptiveGains g = fa::read_gains_file(dir / "arm_gains.json").resolved(1);
  CHECK_NEAR(g.gamma_I, fa::default_arm_gains().gamma_I, 0, 0);
  return flextune_test::report();
}
