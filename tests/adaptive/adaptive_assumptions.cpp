// The assumption checker on the four shipped plants (including the rejection of the arm's
// tip output), against analytic zero dynamics, and the QZ cross-check.
#include <flextune/adaptive/arm_adaptive.hpp>
#include <flextune/adaptive/assumptions.hpp>
#include <flextune/adaptive/files.hpp>

#include "check.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>

namespace fa = flextune::adaptive;
namespace fs = std::filesystem;

namespace {

const fs::path kExamples = fs::path(FLEXTUNE_SOURCE_DIR) / "examples" / "adaptive";

fa::AssumptionReport check_files(const char* plant, const char* reference) {
  return fa::check_assumptions(fa::read_plant_file(kExamples / plant),
                               fa::read_reference_file(kExamples / reference));
}

// Every element of `a` has a partner in `b` within `tol` (and the sizes agree).
bool same_set(const Eigen::VectorXcd& a, const Eigen::VectorXcd& b, double tol) {
  if (a.size() != b.size()) return false;
  for (Eigen::Index i = 0; i < a.size(); ++i) {
    double best = INFINITY;
    for (Eigen::Index j = 0; j < b.size(); ++j) best = std::min(best, std::abs(a(i) - b(j)));
    if (best > tol * std::max(1.0, std::abs(a(i)))) return false;
  }
  return true;
}

}  // namespace

int main() {
  // Case A example: unstable, CB = 0, CAB SPD, no zero dynamics (n = 2m).
  {
    const fa::AssumptionReport r = check_files("case_a_plant.json", "case_a_reference.json");
    CHECK(r.assumption1 && r.assumption2 && r.assumption3 && r.assumption4 && r.all_hold());
    CHECK(r.applicable_case == "A");
    CHECK(r.CB_zero && r.CAB_symmetric_positive_definite);
    CHECK(r.relative_degree == 2);
    CHECK(r.zero_dynamics_eigenvalues.size() == 0);
    CHECK(r.rosenbrock_rank == 6 && r.reference_observability_rank == 4);
    const fa::LinearPlant p = fa::read_plant_file(kExamples / "case_a_plant.json");
    Eigen::EigenSolver<Eigen::MatrixXd> open_loop(p.A);
    CHECK(open_loop.eigenvalues().real().maxCoeff() > 0.5);  // open-loop unstable
  }
  // Case B example: CB SPD, one stable zero.
  {
    const fa::AssumptionReport r = check_files("case_b_plant.json", "case_b_reference.json");
    CHECK(r.all_hold() && r.applicable_case == "B");
    CHECK(r.CB_symmetric_positive_definite && !r.CB_zero && r.relative_degree == 1);
    CHECK(r.zero_dynamics_eigenvalues.size() == 1);
    // The normal-form zero dynamics agree with the invariant zeros found by QZ.
    const fa::LinearPlant p = fa::read_plant_file(kExamples / "case_b_plant.json");
    CHECK(same_set(r.zero_dynamics_eigenvalues, fa::invariant_zeros_qz(p), 1e-9));
    Eigen::EigenSolver<Eigen::MatrixXd> open_loop(p.A);
    CHECK(open_loop.eigenvalues().real().maxCoeff() > 0.0);
  }
  // The arm with output θ: the zero dynamics are the clamped-hub modes, with the modal
  // damping ζ: λ = −ζω ± jω√(1−ζ²), ω = clamped_hub_frequencies_rad_s.
  const flextune::plant::ArmModel arm = flextune::plant::build_arm({});
  {
    const fa::AssumptionReport r = check_files("arm_theta_plant.json", "arm_reference.json");
    CHECK(r.all_hold() && r.applicable_case == "A");
    CHECK(r.relative_degree == 2);
    const double zeta = arm.params.modal_damping_ratio;
    Eigen::VectorXcd expected(2 * arm.modes());
    for (int i = 0; i < arm.modes(); ++i) {
      const double w = arm.clamped_hub_frequencies_rad_s(i);
      expected(2 * i) = {-zeta * w, w * std::sqrt(1 - zeta * zeta)};
      expected(2 * i + 1) = std::conj(expected(2 * i));
    }
    CHECK(same_set(r.zero_dynamics_eigenvalues, expected, 1e-8));
    CHECK(same_set(r.zero_dynamics_eigenvalues,
                   fa::invariant_zeros_qz(fa::arm_linear_plant(arm, fa::ArmOutput::joint_angle)),
                   1e-6));
    CHECK_NEAR(r.CAB(0, 0), arm.params.torque_gain_N_m_per_V * arm.mass.inverse()(0, 0), 1e-12, 0);
    // Non-zero eigenvalues of M11 are the inverses of the zeros (the interpretation in
    // assumptions.hpp); the rest are (numerically) zero.
    int matched = 0;
    for (Eigen::Index i = 0; i < r.m11_eigenvalues.size(); ++i) {
      const std::complex<double> mu = r.m11_eigenvalues(i);
      if (std::abs(mu) < 1e-6) continue;
      double best = INFINITY;
      for (Eigen::Index j = 0; j < expected.size(); ++j) {
        best = std::min(best, std::abs(1.0 / mu - expected(j)) / std::abs(expected(j)));
      }
      CHECK(best < 1e-6);
      ++matched;
    }
    CHECK(matched == 2 * arm.modes());
  }
  // The arm with the tip as output: Assumption 4 holds (CB = 0, CAB > 0) but it is
  // non-minimum phase, so the checker rejects it.
  {
    const fa::AssumptionReport r = check_files("arm_tip_plant.json", "arm_reference.json");
    CHECK(!r.assumption3);
    CHECK(!r.all_hold());
    CHECK(r.zero_dynamics_max_real_part > 0.1);
    CHECK(r.assumption4 && r.applicable_case == "A");
    CHECK(r.FullReport().find("non-minimum phase") != std::string::npos);
    CHECK(same_set(r.zero_dynamics_eigenvalues,
                   fa::invariant_zeros_qz(fa::arm_linear_plant(arm, fa::ArmOutput::tip_position)),
                   1e-6));
  }
  // Assumption 1's product condition fails when a reference eigenvalue is a plant zero.
  {
    const fa::LinearPlant p = fa::read_plant_file(kExamples / "case_b_plant.json");
    const double zero = fa::invariant_zeros_qz(p)(0).real();
    fa::ReferenceModel ref;
    ref.A_M = Eigen::Vector2d(zero, -1.0).asDiagonal();
    ref.B_M = Eigen::MatrixXd::Identity(2, 2);
    ref.C_M = Eigen::MatrixXd::Identity(2, 2);
    const fa::AssumptionReport r = fa::check_assumptions(p, ref);
    CHECK(!r.assumption1 && r.rosenbrock_rank == 5);
    CHECK(r.min_abs_product_minus_one < 1e-10);
    // … and Assumption 2 fails for a reference whose state is not seen by (y_M, ẏ_M).
    ref.A_M = Eigen::Vector3d(-1, -2, -3).asDiagonal();
    ref.B_M = Eigen::MatrixXd::Zero(3, 1);
    ref.C_M = Eigen::MatrixXd::Zero(2, 3);
    ref.C_M(0, 0) = 1;
    ref.C_M(1, 1) = 1;
    const fa::AssumptionReport r2 = fa::check_assumptions(p, ref);
    CHECK(!r2.assumption2 && r2.reference_observability_rank == 2);
  }
  // A CB that is neither zero nor definite: Assumption 4 fails, no case.
  {
    const fa::LinearPlant p = fa::read_plant_file(fs::path(FLEXTUNE_SOURCE_DIR) / "tests" /
                                                  "adaptive" / "data" / "cb_indefinite_plant.json");
    const fa::AssumptionReport r =
        fa::check_assumptions(p, fa::read_reference_file(kExamples / "case_b_reference.json"));
    CHECK(!r.assumption4 && r.applicable_case == "none");
    CHECK(r.to_json()["case"] == "none");
  }
  return flextune_test::report();
}
