// The adaptive PID of DESIGN §7 (Tamura–Ohmori) in closed loop with a linear plant,
// integrated by SUNDIALS through util/ode.hpp.
//
//   u = K_I0 ∫e_y + (K_P0 + K_P1(t)) e_y + K_D1(t) ė_y + K_P2(t) y_M + K_D2(t) ẏ_M,
//   e_y = y_M − y.
//
// Case A (CB = 0, CAB > 0): K_I0 = γ_I H1, K_P0 = γ_I H2, s = H1 e_y + H2 ė_y,
//   K̇_P1 = Γ_P1 s e_yᵀ, K̇_D1 = Γ_D1 s ė_yᵀ, K̇_P2 = Γ_P2 s y_Mᵀ, K̇_D2 = Γ_D2 s ẏ_Mᵀ.
// Case B (CB > 0): no K_D1 term, K_I0 = γ_I H (H = H1), K_P0 given (≥ 0),
//   K̇_P1 = Γ_P1 H e_y e_yᵀ, K̇_P2 = Γ_P2 H e_y y_Mᵀ, K̇_D2 = Γ_D2 H e_y ẏ_Mᵀ.
// All adjustable gains start at zero.
//
// What the controller sees. The control law uses only e_y, ∫e_y, ė_y, y_M and ẏ_M, never
// A, B, C or the disturbances. y_M and ẏ_M = C_M (A_M x_M + B_M u_M) come from the
// reference model, which is the controller's own. ė_y = ẏ_M − ẏ needs the output rate:
// the simulator plays the rate sensor and measures ẏ = C ẋ = C (A x + B u + d_i) from the
// true plant, as a tachometer would (for the arm with output θ, ẏ is the hub rate θ̇). In
// Case A, CB = 0 makes ẏ = C (A x + d_i) a function of the state alone. If Case A is forced
// on a plant with CB ≠ 0, ẏ depends on u and u on ẏ (through K_D1): the sensor loop is
// then solved exactly, (I + K_D1 CB) u = u₀ + K_D1 (ẏ_M − C (A x + d_i)), and a singular
// loop ends the run with a reason. Case B does not use ė_y.
//
// Divergence (|e_y| or a gain norm beyond its bound, a non-finite state, a solver failure,
// or the caller's plant limit) ends the run with stable = false and a reason; it is a
// result, not an exception.
#pragma once

#include <flextune/adaptive/assumptions.hpp>
#include <flextune/adaptive/systems.hpp>
#include <flextune/util/ode.hpp>

#include <Eigen/Dense>

#include <array>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace flextune::adaptive {

/// The designer's gains. Matrices given as 1×1 mean that multiple of the identity; H1, H2
/// hold the diagonals (one entry: the same for every output). Empty fields take the
/// defaults below, chosen for a 2-output plant and scaled to m outputs.
struct AdaptiveGains {
  double gamma_I = 2.0;      ///< γ_I > 0
  Eigen::VectorXd H1;        ///< diag, > 0; default 4 (Case B: the design's H)
  Eigen::VectorXd H2;        ///< diag, > 0; default 2 (Case A only)
  Eigen::MatrixXd K_P0;      ///< Case B only; xᵀK_P0x ≥ 0; default identity
  Eigen::MatrixXd Gamma_P1;  ///< symmetric positive definite; default 20 I
  Eigen::MatrixXd Gamma_D1;  ///< (Case A only)
  Eigen::MatrixXd Gamma_P2;
  Eigen::MatrixXd Gamma_D2;

  /// Every field expanded to its full m-output form (defaults filled in, scalars turned
  /// into multiples of the identity) and validated; throws std::invalid_argument naming
  /// the gain, its value and the rule.
  AdaptiveGains resolved(int outputs) const;
};

/// The four adjustable gain matrices (m×m each; K_D1 stays zero in Case B).
struct GainMatrices {
  Eigen::MatrixXd K_P1, K_D1, K_P2, K_D2;
  /// Frobenius norms in the order K_P1, K_D1, K_P2, K_D2.
  std::array<double, 4> norms() const;
};
inline constexpr std::array<const char*, 4> kGainNames = {"K_P1", "K_D1", "K_P2", "K_D2"};

struct AdaptiveOptions {
  /// Empty: the case follows from CB (case_from_plant); set: forced. A forced case must
  /// fit the plant's relative degree, or the law has no authority over the error it
  /// adapts to: Case B needs CB != 0, Case A needs CB or CAB != 0 (simulate_adaptive
  /// refuses otherwise). Sign and symmetry may fail: forcing is for such experiments.
  std::optional<ControlCase> forced_case;
  double t_final_s = 100.0;  ///< > 0
  /// Samples every this many seconds (t = 0 and t_final included); the error maxima are
  /// taken over the samples, so keep it well below the reference's shortest period.
  double sample_interval_s = 0.01;
  /// At most this many samples (t_final_s / sample_interval_s, rounded up): each stores
  /// the state, the signals and four gain matrices, about 1 kB for the shipped examples,
  /// so the default cap is 200 MB; the default run (100 s at 0.01 s) has 10 000.
  std::size_t max_samples = 200'000;
  /// Divergence: max |e_y| component, and the Frobenius norm of any adjustable gain.
  double max_abs_error = 1e6;
  double max_gain_norm = 1e8;
  /// SUNDIALS settings. Default: CVODE Adams, rtol 1e-8, atol 1e-10. Measured (best of 5,
  /// Release, shipped examples with default gains): Case A 100 s — Adams 0.032 s, ERK
  /// (Cash–Karp) 0.048 s, BDF 0.063 s; Case B 40 s — Adams 0.0064 s, ERK 0.0066 s, BDF
  /// 0.011 s. The loop is not stiff; the error maxima agree to 1e-6 relative with a 100×
  /// tighter run. max_steps counts per sample interval (per solver call).
  ode::Options integrator = default_integrator();
  /// Optional running integral ∫₀ᵗ f(t, x) dt of the plant state, integrated as an extra
  /// state (e.g. the arm's ∫δ² eᵗ dt); reported in AdaptiveResult::quadrature.
  std::function<double(double t_s, const Eigen::VectorXd& x)> quadrature;
  /// Optional extra divergence test on the plant state at every sample: a non-empty
  /// string ends the run (stable = false) with that reason.
  std::function<std::string(double t_s, const Eigen::VectorXd& x)> plant_limit;

  static ode::Options default_integrator();
  /// Throws std::invalid_argument naming the offending option.
  void validate() const;
};

/// Sampled closed-loop signals, one entry per sample time.
struct AdaptiveTrajectory {
  std::vector<double> t_s;
  std::vector<Eigen::VectorXd> x, x_M, y, y_M, y_M_dot, e_y, e_y_dot, integral_e_y, u;
  std::vector<GainMatrices> gains;
  std::size_t size() const { return t_s.size(); }
};

struct AdaptiveResult {
  ControlCase control_case = ControlCase::A;
  bool case_forced = false;
  bool stable = false;
  std::string reason = "not run";  ///< "completed", or why the run ended early
  double t_end_s = 0;
  /// max over samples and outputs of |e_y|, over the whole run and over t ≥ 0.9 t_final
  /// (+∞ when the run diverged); also per output.
  double max_abs_error = std::numeric_limits<double>::infinity();
  double max_abs_error_last_10pct = std::numeric_limits<double>::infinity();
  Eigen::VectorXd max_abs_error_per_output, max_abs_error_last_10pct_per_output;
  GainMatrices final_gains;
  std::array<double, 4> final_gain_norms{};  ///< K_P1, K_D1, K_P2, K_D2 (Frobenius)
  std::array<double, 4> max_gain_norms{};    ///< over the samples
  double quadrature = std::numeric_limits<double>::quiet_NaN();  ///< when requested
  long steps = 0, rhs_evaluations = 0;
  double wall_time_s = 0;
  AdaptiveTrajectory trajectory;

  /// One line: case, stability, errors, gain norms, cost.
  std::string BriefReport() const;
};

/// Runs one closed-loop simulation over [0, t_final]. Misuse (invalid models, gains or
/// options, or CB neither zero nor positive definite without a forced case) throws
/// std::invalid_argument; divergence and solver trouble are results (stable = false).
/// Re-entrant: every call owns its SUNDIALS memory.
AdaptiveResult simulate_adaptive(const LinearPlant& plant, const ReferenceModel& reference,
                                 const AdaptiveGains& gains, const AdaptiveOptions& options);

}  // namespace flextune::adaptive
