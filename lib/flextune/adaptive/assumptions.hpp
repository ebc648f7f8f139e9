// The assumption checker of the adaptive PID (DESIGN §7): for a *known* plant (A, B, C)
// and reference model, reports each of the chapter's Assumptions 1–4 with the numbers
// behind it, and which case (A or B) applies. The controller never calls this: it is a
// separate tool for tests, examples and users who know their plant.
//
// Interpretations (the chapter's excerpt leaves them implicit; flextune's own, stated here):
//
// Assumption 1, "rank [[A, B], [C, 0]] = n + m and λ_i(M11) λ_j(A_M) ≠ 1". With the
//   Rosenbrock matrix R = [[A, B], [C, 0]] invertible, write R⁻¹ = [[M11, M12], [M21, M22]]
//   (M11 is its leading n×n block). The ideal closed loop must follow x* = X x_M,
//   u* = U x_M with A X + B U = X A_M and C X = C_M (the regulator equations), i.e.
//   R [X; U] = [X A_M; C_M]; multiplying by R⁻¹ gives the Stein equation
//   X = M11 X A_M + M12 C_M, which has a unique solution exactly when no product of an
//   eigenvalue of M11 and one of A_M equals 1. (Equivalently: no eigenvalue of A_M is an
//   invariant zero of the plant, since the non-zero eigenvalues of M11 are the inverses of
//   the zeros.) Reported: the rank, the smallest singular value of R, the eigenvalues of
//   M11 and A_M, and min |λ_i(M11) λ_j(A_M) − 1|.
// Assumption 2, rank [C_M; C_M A_M] = n_M: x_M is then a linear function of (y_M, ẏ_M), so
//   the feed-forward K_P2 y_M + K_D2 ẏ_M can represent any U x_M.
// Assumption 3, minimum phase: the zero dynamics are computed, when the relative degree r
//   is uniform (CA^k B = 0 for k < r−1 and CA^{r−1}B invertible), as the restriction of
//   A_cl = (I − B (CA^{r−1}B)⁻¹ C A^{r−1}) A — the dynamics with y held at zero — to the
//   kernel of [C; CA; …; CA^{r−1}] (dimension n − r m). Otherwise as the finite generalised
//   eigenvalues of the pencil ([[A, B], [C, 0]], [[I, 0], [0, 0]]) by QZ (the invariant
//   zeros). Holds when every eigenvalue has a negative real part (none at all: holds).
// Assumption 4, (a) CB = 0 and CAB symmetric positive definite (Case A, relative degree
//   two), or (b) CB symmetric positive definite (Case B, relative degree one).
#pragma once

#include <flextune/adaptive/systems.hpp>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include <string>

namespace flextune::adaptive {

/// Tolerances of the checker; every test is relative to the data's own scale.
struct CheckOptions {
  /// Singular values below rank_tolerance · σ_max count as zero.
  double rank_tolerance = 1e-10;
  /// CB counts as zero when ‖CB‖_F ≤ zero_tolerance · ‖C‖_F ‖B‖_F.
  double zero_tolerance = 1e-10;
  /// A matrix G counts as symmetric when ‖G − Gᵀ‖_F ≤ symmetry_tolerance · ‖G‖_F.
  double symmetry_tolerance = 1e-8;
  /// Assumption 1 fails when min |λ_i(M11) λ_j(A_M) − 1| ≤ product_tolerance.
  double product_tolerance = 1e-8;
  /// Assumption 3 needs max Re λ < −stability_margin · max(1, ‖A‖_F).
  double stability_margin = 1e-10;
};

struct AssumptionReport {
  int states = 0, outputs = 0, reference_states = 0;

  // Assumption 1.
  bool assumption1 = false;
  int rosenbrock_rank = 0;  ///< needs n + m
  double rosenbrock_min_singular_value = 0;
  Eigen::VectorXcd m11_eigenvalues;  ///< empty when R is singular
  Eigen::VectorXcd reference_eigenvalues;
  double min_abs_product_minus_one = 0;  ///< min |λ_i(M11) λ_j(A_M) − 1| (NaN if R singular)

  // Assumption 2.
  bool assumption2 = false;
  int reference_observability_rank = 0;  ///< rank [C_M; C_M A_M], needs n_M

  // Assumption 3.
  bool assumption3 = false;
  int relative_degree = 0;           ///< uniform relative degree, 0 when not uniform
  std::string zero_dynamics_method;  ///< "normal form (r = …)" or "QZ of the Rosenbrock pencil"
  Eigen::VectorXcd zero_dynamics_eigenvalues;
  double zero_dynamics_max_real_part = 0;  ///< −∞ when there are none

  // Assumption 4.
  bool assumption4 = false;
  Eigen::MatrixXd CB, CAB;
  Eigen::VectorXcd CB_eigenvalues, CAB_eigenvalues;
  bool CB_zero = false;
  bool CB_symmetric_positive_definite = false;
  bool CAB_symmetric_positive_definite = false;
  double CB_relative_norm = 0;                 ///< ‖CB‖_F / (‖C‖_F ‖B‖_F)
  double CB_asymmetry = 0, CAB_asymmetry = 0;  ///< ‖G − Gᵀ‖_F / ‖G‖_F
  double CB_min_symmetric_eigenvalue = 0, CAB_min_symmetric_eigenvalue = 0;

  std::string applicable_case;  ///< "A" (4a), "B" (4b) or "none"
  bool all_hold() const { return assumption1 && assumption2 && assumption3 && assumption4; }

  /// One line: the verdicts and the case.
  std::string BriefReport() const;
  /// Several lines with the numbers behind each verdict.
  std::string FullReport() const;
  nlohmann::json to_json() const;
  /// {"assumption_1": bool, …, "all_hold": bool, "case": "A"|"B"|"none"}.
  nlohmann::json verdicts_json() const;
};

/// Runs the four checks. Validates both models (std::invalid_argument on misuse).
AssumptionReport check_assumptions(const LinearPlant& plant, const ReferenceModel& reference,
                                   const CheckOptions& options = {});

/// The invariant zeros of a square (A, B, C): the finite generalised eigenvalues of the
/// Rosenbrock pencil, by QZ. Exposed for cross-checks of the normal-form computation.
Eigen::VectorXcd invariant_zeros_qz(const LinearPlant& plant, const CheckOptions& options = {});

/// Case A when CB = 0, Case B when CB is symmetric positive definite (with the checker's
/// tolerances); otherwise throws std::invalid_argument showing CB. This reads only the
/// sign structure of CB — design knowledge the chapter assumes — never A.
enum class ControlCase { A, B };
ControlCase case_from_plant(const LinearPlant& plant, const CheckOptions& options = {});
std::string case_name(ControlCase c);
/// "A" or "B" (also lower case); throws std::invalid_argument otherwise.
ControlCase parse_case(const std::string& name);
/// Throws std::invalid_argument, showing CB (and CAB), when a case is forced on a plant
/// of the wrong relative degree: Case B with CB = 0 (its law feeds back e_y through CB
/// only, so u cannot act on the error it adapts to), Case A with CB = CAB = 0 (relative
/// degree three or more). The zero test is case_from_plant's.
void check_forced_case(const LinearPlant& plant, ControlCase forced,
                       const CheckOptions& options = {});

/// Matrices and complex vectors in messages and reports.
std::string format_matrix(const Eigen::MatrixXd& m);
std::string format_complex(const Eigen::VectorXcd& v);

}  // namespace flextune::adaptive
