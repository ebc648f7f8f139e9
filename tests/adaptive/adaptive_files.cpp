// Validation of plants, references and gains, in C++ and through the JSON files: misuse
// throws std::invalid_argument naming the matrix (or key) and the sizes.
#include <flextune/adaptive/adaptive_pid.hpp>
#include <flextune/adaptive/assumptions.hpp>
#include <flextune/adaptive/files.hpp>

#include "check.hpp"

#include <cmath>
#include <limits>

namespace fa = flextune::adaptive;
using nlohmann::json;

namespace {

fa::LinearPlant double_integrator() {
  fa::LinearPlant p;
  p.A = Eigen::MatrixXd::Zero(2, 2);
  p.A(0, 1) = 1.0;
  p.B = Eigen::MatrixXd::Zero(2, 1);
  p.B(1, 0) = 1.0;
  p.C = Eigen::MatrixXd::Zero(1, 2);
  p.C(0, 0) = 1.0;
  return p;
}

}  // namespace

int main() {
  // A valid plant completes with zero disturbances and initial state.
  {
    const fa::LinearPlant p = double_integrator().completed();
    CHECK(p.d_i.size() == 2 && p.d_i.isZero(0.0));
    CHECK(p.d_o.size() == 1 && p.x0.size() == 2);
  }
  // Plant shapes, NaN and vector lengths.
  {
    fa::LinearPlant p = double_integrator();
    p.A = Eigen::MatrixXd::Zero(2, 3);
    CHECK_THROWS_WITH(p.validate(), "A must be square, got 2x3");
    p = double_integrator();
    p.B = Eigen::MatrixXd::Zero(3, 1);
    CHECK_THROWS_WITH(p.validate(), "B is 3x1 but A is 2x2");
    p = double_integrator();
    p.C = Eigen::MatrixXd::Zero(1, 3);
    CHECK_THROWS_WITH(p.validate(), "C is 1x3 but A is 2x2");
    p = double_integrator();
    p.C = Eigen::MatrixXd::Identity(2, 2);
    CHECK_THROWS_WITH(p.validate(), "square system");
    p = double_integrator();
    p.A(1, 0) = std::numeric_limits<double>::quiet_NaN();
    CHECK_THROWS_WITH(p.validate(), "A(1,0) = nan is not finite");
    p = double_integrator();
    p.d_i = Eigen::VectorXd::Zero(3);
    CHECK_THROWS_WITH(p.validate(), "d_i has 3 entries, expected 2");
    p = double_integrator();
    p.x0 = Eigen::VectorXd::Constant(2, std::numeric_limits<double>::infinity());
    CHECK_THROWS_WITH(p.validate(), "x0(0,0) = inf is not finite");
  }
  // Reference shapes and the fit to the plant.
  {
    fa::ReferenceModel r;
    r.A_M = Eigen::MatrixXd::Constant(1, 1, -1.0);
    r.B_M = Eigen::MatrixXd::Constant(1, 1, 1.0);
    r.C_M = Eigen::MatrixXd::Constant(1, 1, 1.0);
    r.validate(1);
    CHECK_THROWS_WITH(r.validate(2), "C_M is 1x1 but the plant has 2 outputs");
    r.u_M = Eigen::VectorXd::Zero(2);
    CHECK_THROWS_WITH(r.validate(1), "u_M has 2 entries, expected 1");
    r.u_M = Eigen::VectorXd::Constant(1, 0.5);
    r.u_M_sin_amplitude = Eigen::VectorXd::Constant(1, 2.0);
    r.u_M_sin_omega_rad_s = 3.0;
    const fa::ReferenceModel c = r.completed(1);
    CHECK_NEAR(c.input(0.7)(0), 0.5 + 2.0 * std::sin(2.1), 1e-15, 0);
    r.u_M_sin_omega_rad_s = -1.0;
    CHECK_THROWS_WITH(r.validate(1), "omega_rad_s = -1 must be finite and >= 0");
    r.u_M_sin_omega_rad_s = 1.0;
    r.B_M = Eigen::MatrixXd::Constant(2, 1, 1.0);
    CHECK_THROWS_WITH(r.validate(1), "B_M is 2x1 but A_M is 1x1");
  }
  // Gains: scalars are multiples of the identity; the rules name the gain and its value.
  {
    fa::AdaptiveGains g;
    const fa::AdaptiveGains d = g.resolved(2);
    CHECK_NEAR(d.gamma_I, 2.0, 0, 0);
    CHECK(d.H1.isApprox(Eigen::Vector2d(4, 4)) && d.H2.isApprox(Eigen::Vector2d(2, 2)));
    CHECK(d.K_P0.isApprox(Eigen::Matrix2d::Identity()));
    CHECK(d.Gamma_D2.isApprox(20 * Eigen::Matrix2d::Identity()));
    g.Gamma_P1 = Eigen::MatrixXd::Constant(1, 1, 5.0);
    CHECK(g.resolved(3).Gamma_P1.isApprox(5 * Eigen::Matrix3d::Identity()));
    g.H1 = Eigen::Vector3d(1, 2, 3);
    CHECK_THROWS_WITH(g.resolved(2), "H1 = [[1, 2, 3]] has 3 entries, expected 1 or 2");
    g = fa::AdaptiveGains{};
    g.gamma_I = 0.0;
    CHECK_THROWS_WITH(g.resolved(2), "gamma_I = 0 must be finite and positive");
    g = fa::AdaptiveGains{};
    g.H2 = Eigen::Vector2d(1, -1);
    CHECK_THROWS_WITH(g.resolved(2), "H2 = [[1, -1]] must have finite positive entries");
    g = fa::AdaptiveGains{};
    g.Gamma_D1 = (Eigen::MatrixXd(2, 2) << 1, 2, 0, 1).finished();
    CHECK_THROWS_WITH(g.resolved(2), "Gamma_D1 = [[1, 2], [0, 1]] must be symmetric positive");
    g = fa::AdaptiveGains{};
    g.K_P0 = Eigen::MatrixXd::Constant(1, 1, -1.0);
    CHECK_THROWS_WITH(g.resolved(2), "K_P0 = [[-1, 0], [0, -1]] must be positive semidefinite");
    g = fa::AdaptiveGains{};
    g.Gamma_P2 = Eigen::MatrixXd::Zero(3, 3);
    CHECK_THROWS_WITH(g.resolved(2), "Gamma_P2 = [[0, 0, 0], [0, 0, 0], [0, 0, 0]] is 3x3");
  }
  // The case from CB, and a CB that is neither.
  {
    CHECK(fa::case_from_plant(double_integrator()) == fa::ControlCase::A);
    fa::LinearPlant b = double_integrator();
    b.C(0, 1) = 1.0;  // CB = 1
    CHECK(fa::case_from_plant(b) == fa::ControlCase::B);
    b.C(0, 1) = -1.0;  // CB = −1
    CHECK_THROWS_WITH(fa::case_from_plant(b), "CB = [[-1]] is neither zero");
    CHECK(fa::parse_case("b") == fa::ControlCase::B);
    CHECK_THROWS_WITH(fa::parse_case("C"), "unknown case 'C'");
  }
  // JSON: keys, shapes, nulls, unknown keys, and a round trip.
  {
    const json plant = {
        {"A", {{0, 1}, {0, 0}}}, {"B", {{0}, {1}}}, {"C", {{1, 0}}}, {"d_o", {0.5}}};
    const fa::LinearPlant p = fa::plant_from_json(plant, "p.json");
    CHECK(p.states() == 2 && p.d_o(0) == 0.5);
    CHECK(fa::plant_from_json(fa::plant_to_json(p), "round trip").A.isApprox(p.A));
    json bad = plant;
    bad.erase("B");
    CHECK_THROWS_WITH(fa::plant_from_json(bad, "p.json"), "p.json: missing key 'B'");
    bad = plant;
    bad["A"] = {0, 1};
    CHECK_THROWS_WITH(fa::plant_from_json(bad, "p.json"), "'A' must be a matrix");
    bad = plant;
    bad["A"][1][0] = nullptr;
    CHECK_THROWS_WITH(fa::plant_from_json(bad, "p.json"),
                      "p.json: 'A'[1][0] must be a finite number, got null");
    bad = plant;
    bad["a"] = 1;
    CHECK_THROWS_WITH(fa::plant_from_json(bad, "p.json"), "unknown key 'a' in the plant");
    bad = plant;
    bad["B"] = {{0}, {1}, {2}};
    CHECK_THROWS_WITH(fa::plant_from_json(bad, "p.json"), "p.json: plant: B is 3x1 but A is 2x2");

    const json ref = {{"A_M", {{-1}}},
                      {"B_M", {{1}}},
                      {"C_M", {{1}}},
                      {"u_M", {1}},
                      {"u_M_sin", {{"amplitude", {0.5}}, {"omega_rad_s", 2}}}};
    const fa::ReferenceModel r = fa::reference_from_json(ref, "r.json");
    CHECK_NEAR(r.u_M_sin_omega_rad_s, 2.0, 0, 0);
    CHECK(fa::reference_from_json(fa::reference_to_json(r), "rt").u_M_sin_amplitude(0) == 0.5);
    json bad_ref = ref;
    bad_ref["u_M_sin"].erase("omega_rad_s");
    CHECK_THROWS_WITH(fa::reference_from_json(bad_ref, "r.json"), "missing key 'omega_rad_s'");

    const json gains = {
        {"gamma_I", 2},   {"H1", {4, 4}},   {"H2", {2, 2}},   {"K_P0", {{1, 0}, {0, 1}}},
        {"Gamma_P1", 20}, {"Gamma_D1", 20}, {"Gamma_P2", 20}, {"Gamma_D2", 20}};
    const fa::AdaptiveGains g = fa::gains_from_json(gains, "g.json").resolved(2);
    CHECK(g.Gamma_P1.isApprox(20 * Eigen::Matrix2d::Identity()));
    json bad_gains = gains;
    bad_gains["Gamma_P2"] = {{1, 0}, {0, -1}};
    CHECK_THROWS_WITH(fa::gains_from_json(bad_gains, "g.json"),
                      "g.json: gains: Gamma_P2 = [[1, 0], [0, -1]] must be symmetric positive");
    bad_gains = gains;
    bad_gains["gamma"] = 1;
    CHECK_THROWS_WITH(fa::gains_from_json(bad_gains, "g.json"), "unknown key 'gamma'");
  }
  return flextune_test::report();
}
