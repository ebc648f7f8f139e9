// The shipped arm examples (examples/adaptive/arm_*.json) against expectations derived
// here, not by the library code that once wrote them:
//  - arm_reference.json: the smooth step of time constant τ = 0.5 s to 24°, written out by
//    hand: A_M = [[0, 1], [−1/τ², −2/τ]] = [[0, 1], [−4, −4]], B_M = [0; 4], C_M = [1, 0];
//  - arm_gains.json: the numbers its description states (γ_I 400, H1 2, H2 1, K_P0 0,
//    every Γ 1e4);
//  - arm_theta_plant.json (6 states, input u in V, output θ): the physics of a free hub,
//    from the DESIGN §1 defaults only (ku = 0.035 N m/V, bv = 3 N m s, L = 0.7 m): a rigid
//    rotation at rest is an equilibrium (A e_θ = 0); a steady rotation needs the torque
//    bv θ̇, so u = bv/ku · θ̇ holds it (A·[0; θ̇ e_θ] + B u = [θ̇ e_θ; 0]); one real pole near
//    −bv/J_total (J_total = Jh + ρL³/3 + Mt L², the rigid arm's inertia); two lightly
//    damped oscillatory pairs; controllable and observable (PBH ranks computed with
//    Eigen); relative degree 2 with CAB > 0 and no zero on the positive real axis;
//  - arm_tip_plant.json: the same A and B; a rigid rotation moves the tip by L; the
//    transfer function to the tip changes sign twice on the positive real axis: two real
//    zeros in the right half plane, non-minimum phase (why the checker must reject it).
#include <flextune/adaptive/files.hpp>

#include "check.hpp"

#include <Eigen/Eigenvalues>

#include <cmath>
#include <complex>
#include <cstdio>
#include <filesystem>

namespace fa = flextune::adaptive;
namespace fs = std::filesystem;

namespace {

constexpr double kPi = 3.14159265358979323846;
// DESIGN §1 defaults.
constexpr double kKu = 0.035, kBv = 3.0, kL = 0.7, kJh = 2.0, kRho = 0.324, kMt = 0.5;

// PBH rank test: rank [A − λI, B] (or [A − λI; C]) = n at every eigenvalue λ of A, via the
// smallest singular value relative to the largest.
bool pbh_full_rank(const Eigen::MatrixXd& A, const Eigen::MatrixXd& BorC, bool controllability) {
  const Eigen::Index n = A.rows();
  const Eigen::ComplexEigenSolver<Eigen::MatrixXcd> eig(A.cast<std::complex<double>>());
  for (Eigen::Index k = 0; k < n; ++k) {
    const Eigen::MatrixXcd shifted =
        A.cast<std::complex<double>>() - eig.eigenvalues()(k) * Eigen::MatrixXcd::Identity(n, n);
    Eigen::MatrixXcd test;
    if (controllability) {
      test.resize(n, n + BorC.cols());
      test << shifted, (BorC / BorC.norm()).cast<std::complex<double>>();
    } else {
      test.resize(n + BorC.rows(), n);
      test << shifted, (BorC / BorC.norm()).cast<std::complex<double>>();
    }
    const Eigen::JacobiSVD<Eigen::MatrixXcd> svd(test);
    const auto& s = svd.singularValues();
    // An uncontrollable (unobservable) mode leaves the smallest singular value at rounding
    // level, ~eps·s_max = 6e-12 here; the arm's smallest is 7.9e-6 (B, the 145 rad/s mode).
    if (s(s.size() - 1) <= 1e3 * 2.220446049250313e-16 * s(0)) {
      std::printf("PBH: rank deficient at %.4g%+.4gi (singular values %.3g / %.3g)\n",
                  eig.eigenvalues()(k).real(), eig.eigenvalues()(k).imag(), s(s.size() - 1), s(0));
      return false;
    }
  }
  return true;
}

// G(s) = C (sI − A)⁻¹ B at real s.
double transfer(const fa::LinearPlant& p, double s) {
  const Eigen::MatrixXd sI_A = s * Eigen::MatrixXd::Identity(p.states(), p.states()) - p.A;
  return (p.C * sI_A.partialPivLu().solve(p.B))(0, 0);
}

// Sign changes of G on s ∈ [1e-3, 1e4] (log-spaced).
int sign_changes(const fa::LinearPlant& p) {
  int changes = 0;
  double previous = transfer(p, 1e-3);
  for (int k = 1; k <= 700; ++k) {
    const double g = transfer(p, 1e-3 * std::pow(10.0, k / 100.0));
    if ((g > 0) != (previous > 0)) ++changes;
    previous = g;
  }
  return changes;
}

}  // namespace

int main() {
  const fs::path dir = fs::path(FLEXTUNE_SOURCE_DIR) / "examples" / "adaptive";

  // The reference: the critically damped filter, by hand.
  {
    const fa::ReferenceModel r = fa::read_reference_file(dir / "arm_reference.json");
    Eigen::MatrixXd A_M(2, 2), B_M(2, 1), C_M(1, 2);
    A_M << 0, 1, -4, -4;
    B_M << 0, 4;
    C_M << 1, 0;
    CHECK(r.A_M == A_M);
    CHECK(r.B_M == B_M);
    CHECK(r.C_M == C_M);
    CHECK(r.u_M.size() == 1);
    if (r.u_M.size() == 1) CHECK_NEAR(r.u_M(0), 24 * kPi / 180, 1e-15, 0);
    CHECK(r.x_M0.size() == 0 || r.x_M0.isZero(0.0));
  }
  // The gains, as their description states them.
  {
    const fa::AdaptiveGains g = fa::read_gains_file(dir / "arm_gains.json").resolved(1);
    CHECK(g.gamma_I == 400.0);
    CHECK(g.H1(0) == 2.0 && g.H2(0) == 1.0);
    CHECK(g.K_P0(0, 0) == 0.0);
    CHECK(g.Gamma_P1(0, 0) == 1e4 && g.Gamma_D1(0, 0) == 1e4);
    CHECK(g.Gamma_P2(0, 0) == 1e4 && g.Gamma_D2(0, 0) == 1e4);
  }

  const fa::LinearPlant theta = fa::read_plant_file(dir / "arm_theta_plant.json");
  const fa::LinearPlant tip = fa::read_plant_file(dir / "arm_tip_plant.json");
  CHECK(theta.states() == 6 && theta.inputs() == 1 && theta.outputs() == 1);
  CHECK(tip.states() == 6 && tip.inputs() == 1 && tip.outputs() == 1);
  if (theta.states() != 6 || tip.states() != 6) return flextune_test::report();
  CHECK(tip.A == theta.A && tip.B == theta.B);

  // The physics of the free hub.
  {
    Eigen::VectorXd rotation = Eigen::VectorXd::Zero(6);
    rotation(0) = 1.0;
    CHECK((theta.A * rotation).isZero(1e-12));  // no restoring torque on a rigid rotation
    const double rate = 0.2;                    // rad/s
    Eigen::VectorXd spinning = Eigen::VectorXd::Zero(6);
    spinning(3) = rate;
    const Eigen::VectorXd z_dot = theta.A * spinning + theta.B * (kBv / kKu * rate);
    Eigen::VectorXd expected = Eigen::VectorXd::Zero(6);
    expected(0) = rate;
    CHECK((z_dot - expected).cwiseAbs().maxCoeff() <= 1e-12);
    // Outputs of a rigid rotation by 1 rad: θ = 1, the tip moves by L.
    CHECK_NEAR((theta.C * rotation)(0), 1.0, 0, 1e-15);
    CHECK_NEAR((tip.C * rotation)(0), kL, 1e-15, 0);
  }
  // Poles: 0, one real pole near −bv/J_total, two lightly damped pairs.
  {
    const Eigen::EigenSolver<Eigen::MatrixXd> eig(theta.A);
    const double j_total = kJh + kRho * kL * kL * kL / 3 + kMt * kL * kL;
    int zero = 0, real_negative = 0, pairs = 0;
    for (Eigen::Index k = 0; k < 6; ++k) {
      const std::complex<double> l = eig.eigenvalues()(k);
      if (std::abs(l) < 1e-9) {
        ++zero;
      } else if (std::fabs(l.imag()) < 1e-9) {
        ++real_negative;
        std::printf("real pole %.6f, rigid-arm estimate -bv/J_total = %.6f\n", l.real(),
                    -kBv / j_total);
        // The beam's flexibility lowers the effective inertia seen by the hub damper only
        // slightly (measured: within 1 %).
        CHECK_NEAR(l.real(), -kBv / j_total, 0.05, 0);
      } else if (l.imag() > 0) {
        ++pairs;
        const double zeta = -l.real() / std::abs(l);
        std::printf("oscillatory pole %.4f%+.4fi: %.3f rad/s, damping ratio %.4f\n", l.real(),
                    l.imag(), std::abs(l), zeta);
        CHECK(zeta > 0 && zeta < 0.1);  // stable and lightly damped (ζ = 0.005 per mode)
      }
    }
    CHECK(zero == 1 && real_negative == 1 && pairs == 2);
  }
  // Ranks: controllable from u, observable from θ and from the tip.
  CHECK(pbh_full_rank(theta.A, theta.B, true));
  CHECK(pbh_full_rank(theta.A, theta.C, false));
  CHECK(pbh_full_rank(tip.A, tip.C, false));
  // Relative degree and zeros.
  {
    const double cb = (theta.C * theta.B)(0, 0), cab = (theta.C * theta.A * theta.B)(0, 0);
    std::printf("theta: CB = %g, CAB = %g; tip: CB = %g, CAB = %g\n", cb, cab,
                (tip.C * tip.B)(0, 0), (tip.C * tip.A * tip.B)(0, 0));
    CHECK(cb == 0.0);  // collocated, relative degree 2 (Case A)
    CHECK(cab > 0);
    CHECK((tip.C * tip.B).isZero(0.0));
    const int theta_changes = sign_changes(theta), tip_changes = sign_changes(tip);
    std::printf("sign changes of G(s) on s > 0: theta %d, tip %d\n", theta_changes, tip_changes);
    CHECK(theta_changes == 0);  // no real zero in the right half plane
    // Two: with two modes the tip's four zeros come as two ± pairs of real zeros (of the
    // undamped beam, shifted slightly by damping), one of each pair in the right half
    // plane: non-minimum phase.
    CHECK(tip_changes == 2);
  }
  return flextune_test::report();
}
