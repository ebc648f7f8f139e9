// A Lyapunov function of the Case A closed loop, built from the true plant matrices, is
// non-increasing along the simulated trajectory, and its decrease equals the integral of
// the dissipation it predicts (which checks the simulator's adaptation laws term by term).
//
// Derivation (flextune's, following the construction DESIGN §7 describes; the chapter's own
// V is not in the excerpt). Plant with CB = 0, CAB = G symmetric positive definite and no
// zero dynamics (n = 2m, as the shipped 4-state example): in the coordinates
// z1 = C x, z2 = C A x (T = [C; CA] invertible),
//   ż1 = z2 + d1,  ż2 = A21 z1 + A22 z2 + G u + d2,  y = z1 + d_o,
// with [A21 A22] = C A² T⁻¹, d1 = C d_i, d2 = C A d_i. Reference with C_M B_M = 0 and
// constant u_M: ÿ_M = −Ω y_M − Ξ ẏ_M + C_M A_M B_M u_M, [Ω Ξ] = −C_M A_M² [C_M; C_M A_M]⁻¹.
// Write Λ = H2⁻¹H1, r = ė + Λe (so s = H2 r), ρ = Λ∫e + e (so ρ̇ = r and the fixed part
// K_I0∫e + K_P0 e = γ_I H2 ρ). Then
//   ë = −(Ω + A21) y_M − (Ξ + A22) ẏ_M + A21 e + A22 ė + c − G u,
//   c = A21 d_o + A22 d1 − d2 + C_M A_M B_M u_M.
// Ideal gains (any k > 0 will do below if it is large enough):
//   K_P1* = G⁻¹A21 + kΛ, K_D1* = G⁻¹A22 + k I, K_P2* = −G⁻¹(Ω + A21), K_D2* = −G⁻¹(Ξ + A22),
// and ρ̄ = ρ − (γ_I H2)⁻¹ G⁻¹ c, K̃ = K − K*, φ = (e, ė, y_M, ẏ_M). Then
//   ṙ = −G k r − G γ_I H2 ρ̄ − G K̃φ + Λ ė.
// With
//   V = ½ rᵀ G⁻¹ r + ½ γ_I ρ̄ᵀ H2 ρ̄ + ½ α eᵀe + ½ Σ_j tr(K̃_jᵀ (Γ_j H2)⁻¹ K̃_j)
// (Γ_j H2 symmetric: true for scalar Γ and diagonal H2), the adaptation laws
// K̇_j = Γ_j s φ_jᵀ = Γ_j H2 r φ_jᵀ make the gain terms cancel −rᵀK̃φ, the ρ̄ term cancels
// −γ_I rᵀH2ρ̄, and with ė = r − Λe what remains is
//   V̇ = −[r; e]ᵀ Q [r; e],  Q = [[k I − S, −N/2], [−Nᵀ/2, α Λ]],
//   S = sym(G⁻¹Λ), N = α I − G⁻¹Λ²,
// positive definite once k > λ_max(S + ¼ N (αΛ)⁻¹ Nᵀ). This is where CAB symmetric
// positive definite is used: G⁻¹ weights r. V̇ ≤ 0 only, not < 0 (ρ̄ and K̃ do not appear),
// so convergence of e, ė follows by Barbalat, not from V alone.
#include <flextune/adaptive/adaptive_pid.hpp>
#include <flextune/adaptive/files.hpp>

#include "check.hpp"

#include <cstdio>
#include <filesystem>

namespace fa = flextune::adaptive;
namespace fs = std::filesystem;
using Eigen::MatrixXd;
using Eigen::VectorXd;

int main() {
  const fs::path dir = fs::path(FLEXTUNE_SOURCE_DIR) / "examples" / "adaptive";
  const fa::LinearPlant plant = fa::read_plant_file(dir / "case_a_plant.json").completed();
  const fa::ReferenceModel ref =
      fa::read_reference_file(dir / "case_a_reference.json").completed(plant.outputs());
  const fa::AdaptiveGains gains = fa::AdaptiveGains{}.resolved(plant.outputs());
  const int m = plant.outputs();
  CHECK(plant.states() == 2 * m);

  // The true matrices in normal form.
  MatrixXd T(2 * m, 2 * m);
  T << plant.C, plant.C * plant.A;
  const MatrixXd G = plant.C * plant.A * plant.B;
  CHECK((plant.C * plant.B).isZero(0.0));
  const MatrixXd A2 = plant.C * plant.A * plant.A * T.inverse();
  const MatrixXd A21 = A2.leftCols(m), A22 = A2.rightCols(m);
  const VectorXd d1 = plant.C * plant.d_i, d2 = plant.C * plant.A * plant.d_i;
  MatrixXd O(2 * m, ref.states());
  O << ref.C_M, ref.C_M * ref.A_M;
  CHECK((ref.C_M * ref.B_M).isZero(0.0));
  const MatrixXd OmegaXi = -ref.C_M * ref.A_M * ref.A_M * O.inverse();
  const MatrixXd Omega = OmegaXi.leftCols(m), Xi = OmegaXi.rightCols(m);
  const VectorXd c = A21 * plant.d_o + A22 * d1 - d2 + ref.C_M * ref.A_M * ref.B_M * ref.u_M;

  const MatrixXd H1 = gains.H1.asDiagonal(), H2 = gains.H2.asDiagonal();
  const MatrixXd Lambda = H2.inverse() * H1;
  const MatrixXd G_inv = G.inverse();
  const double alpha = 1.0;
  const MatrixXd S = 0.5 * (G_inv * Lambda + (G_inv * Lambda).transpose());
  const MatrixXd N = alpha * MatrixXd::Identity(m, m) - G_inv * Lambda * Lambda;
  const MatrixXd W = S + 0.25 * N * (alpha * Lambda).inverse() * N.transpose();
  const double k = 2.0 * Eigen::SelfAdjointEigenSolver<MatrixXd>(0.5 * (W + W.transpose()))
                             .eigenvalues()
                             .maxCoeff() +
                   1.0;
  MatrixXd Q(2 * m, 2 * m);
  Q << k * MatrixXd::Identity(m, m) - S, -0.5 * N, -0.5 * N.transpose(), alpha * Lambda;
  CHECK(Eigen::SelfAdjointEigenSolver<MatrixXd>(Q).eigenvalues().minCoeff() > 0.0);

  const MatrixXd I = MatrixXd::Identity(m, m);
  const MatrixXd K_star[4] = {G_inv * A21 + k * Lambda, G_inv * A22 + k * I, -G_inv * (Omega + A21),
                              -G_inv * (Xi + A22)};
  const MatrixXd Gammas[4] = {gains.Gamma_P1, gains.Gamma_D1, gains.Gamma_P2, gains.Gamma_D2};
  const VectorXd rho_offset = (gains.gamma_I * H2).inverse() * G_inv * c;

  fa::AdaptiveOptions options;
  options.t_final_s = 20.0;
  options.sample_interval_s = 1e-3;
  options.integrator.relative_tolerance = 1e-10;
  options.integrator.absolute_tolerance = {1e-12};
  const fa::AdaptiveResult run = fa::simulate_adaptive(plant, ref, gains, options);
  CHECK(run.stable);
  const fa::AdaptiveTrajectory& tr = run.trajectory;

  std::vector<double> V(tr.size()), dissipation(tr.size());
  for (std::size_t i = 0; i < tr.size(); ++i) {
    const VectorXd& e = tr.e_y[i];
    const VectorXd r = tr.e_y_dot[i] + Lambda * e;
    const VectorXd rho_bar = Lambda * tr.integral_e_y[i] + e - rho_offset;
    const MatrixXd K[4] = {tr.gains[i].K_P1, tr.gains[i].K_D1, tr.gains[i].K_P2, tr.gains[i].K_D2};
    double v = 0.5 * r.dot(G_inv * r) + 0.5 * gains.gamma_I * rho_bar.dot(H2 * rho_bar) +
               0.5 * alpha * e.squaredNorm();
    for (int j = 0; j < 4; ++j) {
      const MatrixXd Kt = K[j] - K_star[j];
      v += 0.5 * (Kt.transpose() * (Gammas[j] * H2).inverse() * Kt).trace();
    }
    V[i] = v;
    VectorXd xi(2 * m);
    xi << r, e;
    dissipation[i] = xi.dot(Q * xi);
  }

  // Non-increasing, sample to sample (up to the integration tolerance).
  double worst_increase = 0.0;
  for (std::size_t i = 1; i < V.size(); ++i)
    worst_increase = std::max(worst_increase, V[i] - V[i - 1]);
  std::fprintf(stderr, "k = %.4g, V(0) = %.6g, V(20 s) = %.6g, worst increase %.3g\n", k, V[0],
               V.back(), worst_increase);
  CHECK(worst_increase <= 1e-8 * V[0]);
  CHECK(V.back() < V[0]);

  // V(t) + ∫₀ᵗ ξᵀQξ dt = V(0): the decrease is exactly the predicted dissipation
  // (trapezoid rule on 1 ms samples).
  double integral = 0.0, worst_balance = 0.0;
  for (std::size_t i = 1; i < V.size(); ++i) {
    integral += 0.5 * (dissipation[i] + dissipation[i - 1]) * (tr.t_s[i] - tr.t_s[i - 1]);
    worst_balance = std::max(worst_balance, std::fabs(V[i] + integral - V[0]));
  }
  std::fprintf(stderr, "energy balance: worst |V(t) + int Q - V(0)| = %.3g (V(0) = %.6g)\n",
               worst_balance, V[0]);
  CHECK(worst_balance <= 1e-4 * V[0]);
  return flextune_test::report();
}
