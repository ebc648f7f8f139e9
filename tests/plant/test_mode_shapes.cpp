// Mode shapes of the clamped-free beam (DESIGN §1): orthonormality, boundary conditions,
// the closed-form first moment, and the stiffness matrix K_ii = EI β_i⁴ / L³.
#include <flextune/plant/arm.hpp>
#include <flextune/plant/mode_shapes.hpp>

#include "check.hpp"
#include "quadrature.hpp"

#include <cmath>

using namespace flextune::plant;
using flextune_test::integrate;

int main() {
  for (int i = 1; i <= kMaxModes; ++i) {
    // Clamped at ξ = 0, free at ξ = 1.
    CHECK_NEAR(phi(i, 0.0), 0.0, 0, 1e-12);
    CHECK_NEAR(phi(i, 0.0, 1), 0.0, 0, 1e-12);
    CHECK_NEAR(phi(i, 1.0, 2), 0.0, 0, 1e-6 * std::pow(beta(i), 2));
    CHECK_NEAR(phi(i, 1.0, 3), 0.0, 0, 1e-6 * std::pow(beta(i), 3));
    CHECK_NEAR(std::fabs(phi(i, 1.0)), 2.0, 1e-9, 0);
    // ∫ξφ_i = 2/β_i², as the mass matrix uses (β_i carry 11 digits, so 1e-8 relative).
    CHECK_NEAR(integrate([&](double x) { return x * phi(i, x); }, 0, 1), first_moment(i), 1e-8,
               1e-12);
    for (int j = 1; j <= kMaxModes; ++j) {
      const double mass = integrate([&](double x) { return phi(i, x) * phi(j, x); }, 0, 1);
      CHECK_NEAR(mass, i == j ? 1.0 : 0.0, 0, 1e-9);
      const double bending = integrate([&](double x) { return phi(i, x, 2) * phi(j, x, 2); }, 0, 1);
      CHECK_NEAR(bending, i == j ? std::pow(beta(i), 4) : 0.0, 1e-9, 1e-6);
    }
  }
  CHECK_THROWS(phi(0, 0.5), std::invalid_argument);
  CHECK_THROWS(phi(6, 0.5), std::invalid_argument);

  ArmParams p;
  p.modes = 5;
  const ArmModel m = build_arm(p);
  const double EI = p.flexural_rigidity_N_m2, L = p.link_length_m;
  for (int i = 0; i <= 5; ++i) {
    for (int j = 0; j <= 5; ++j) {
      const double expected = (i == j && i > 0) ? EI * std::pow(beta(i), 4) / (L * L * L) : 0.0;
      CHECK_NEAR(m.stiffness(i, j), expected, 1e-12, 1e-9);
    }
  }
  // M symmetric positive definite; D symmetric positive semi-definite.
  CHECK((m.mass - m.mass.transpose()).norm() < 1e-12);
  CHECK(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(m.mass).eigenvalues().minCoeff() > 0);
  CHECK((m.damping - m.damping.transpose()).norm() < 1e-9 * m.damping.norm());
  CHECK(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(m.damping).eigenvalues().minCoeff() > -1e-9);
  // M_00 = Jh + ρL³/3 + Mt L² (+ Jt = 0).
  CHECK_NEAR(
      m.mass(0, 0),
      p.hub_inertia_kg_m2 + p.mass_per_length_kg_m * L * L * L / 3 + p.payload_mass_kg * L * L,
      1e-14, 0);
  // Modal damping: in the clamped-hub modes, D_qq becomes diag(2ζω).
  const Eigen::MatrixXd Mqq = m.mass.bottomRightCorner(5, 5),
                        Kqq = m.stiffness.bottomRightCorner(5, 5);
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> eig(Kqq, Mqq);
  const Eigen::MatrixXd modal_damping =
      eig.eigenvectors().transpose() * m.damping.bottomRightCorner(5, 5) * eig.eigenvectors();
  for (int i = 0; i < 5; ++i) {
    CHECK_NEAR(modal_damping(i, i), 2 * p.modal_damping_ratio * std::sqrt(eig.eigenvalues()(i)),
               1e-9, 0);
  }
  return flextune_test::report();
}
