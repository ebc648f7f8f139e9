// The flexible arm (DESIGN §1) as a linear plant for the adaptive PID, and the step task
// of the comparison with the tuned MPID (DESIGN §7; the `compare` command).
//
// State z = [x; ẋ], x = [θ, q_1..q_N]:  ż = A z + B u with
//   A = [[0, I], [−M⁻¹K, −M⁻¹D]],  B = [0; M⁻¹ e₀ ku],
// output θ (C = [1, 0, …]: collocated, CB = 0, CAB = ku (M⁻¹)₀₀ > 0, Case A) or the tip
// position y_tip = L θ + φ(1)ᵀ q (non-collocated: non-minimum phase).
#pragma once

#include <flextune/adaptive/adaptive_pid.hpp>
#include <flextune/adaptive/systems.hpp>
#include <flextune/plant/arm.hpp>
#include <flextune/util/units.hpp>

#include <limits>
#include <string>
#include <vector>

namespace flextune::adaptive {

enum class ArmOutput { joint_angle, tip_position };

/// The arm's linear state-space model (no disturbances, zero initial state).
LinearPlant arm_linear_plant(const plant::ArmModel& arm, ArmOutput output);

/// The smooth step: a critically damped second-order filter of a step to `target`,
///   ÿ_M = (target − y_M)/τ² − 2 ẏ_M/τ,   y_M(t) = target (1 − (1 + t/τ) e^{−t/τ}),
/// as A_M = [[0, 1], [−1/τ², −2/τ]], B_M = [0; 1/τ²], C_M = [1, 0], u_M = [target].
ReferenceModel smooth_step_reference(double target, double time_constant_s);

/// Adaptive gains that work on the default arm (examples/adaptive/arm_gains.json holds
/// the same numbers); chosen by measurement, see arm_adaptive.cpp.
AdaptiveGains default_arm_gains();

/// The step task of DESIGN §2 with the adaptive PID on output θ.
struct ArmAdaptiveTask {
  double theta_ref_rad = util::deg_to_rad(24.0);  // as an option or file of 24 deg reads
  /// τ of smooth_step_reference (> 0): y_M reaches 90 % of θref at t ≈ 3.9 τ.
  double reference_time_constant_s = 0.5;
  double t_final_s = 10.0;          ///< DESIGN §3's ts
  double sample_interval_s = 1e-3;  ///< the returned time series
  /// Divergence bounds of DESIGN §3: |θ − θref| > π rad or |δ| > L/2 end the run.
  double max_abs_error_rad = 3.14159265358979323846;
  double max_abs_deflection_fraction_of_length = 0.5;

  /// Throws std::invalid_argument naming the offending field.
  void validate() const;
};

struct ArmAdaptiveResult {
  bool stable = false;
  std::string reason = "not run";
  double t_end_s = 0;
  /// DESIGN §3's criterion ∫₀^t_final δ² eᵗ dt (m² s), integrated as a quadrature state;
  /// +∞ when the run diverged.
  double criterion_m2_s = std::numeric_limits<double>::infinity();
  /// Sampled every task.sample_interval_s (t = 0 and t_final included).
  std::vector<double> t_s, theta_rad, theta_dot_rad_s, theta_model_rad, u_V, delta_m, delta_dot_m_s,
      y_tip_m;
  AdaptiveResult closed_loop;  ///< the full adaptive run (gains, errors, statistics)
};

/// The arm run's integrator: ARKODE ERK (Cash–Karp), rtol 1e-8, atol 1e-10. Measured on the
/// default task: criterion within 6e-8 relative of a 100× tighter run in 0.016 s (CVODE
/// Adams: 4e-6 relative, 0.019 s; BDF: 2e-6, 0.019 s); DESIGN §4 asks for 1e-6.
ode::Options default_arm_integrator();

/// Simulates the adaptive PID on `arm` (output θ) tracking the smooth step to θref.
/// Misuse throws std::invalid_argument; divergence is a result (stable = false).
/// Re-entrant (may run in parallel threads on a shared ArmModel).
ArmAdaptiveResult simulate_arm_adaptive(const plant::ArmModel& arm, const AdaptiveGains& gains,
                                        const ArmAdaptiveTask& task,
                                        const ode::Options& integrator = default_arm_integrator());

}  // namespace flextune::adaptive
