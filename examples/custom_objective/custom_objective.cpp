// An objective of one's own through flextune::tune::tune(): a two-mass drive (a motor
// coupled to its load by a compliant shaft) with a PD loop on the load's angle and the
// motor's rate, u = Kp (r − θ_load) − Kd ω_motor, simulated here by fixed-step RK4, not by
// flextune's arm. The objective is the load's ITAE; two requirements are this plant's own
// metrics, load overshoot and peak shaft torque, which flextune's simulator knows nothing
// of. tune() searches Kp and Kd on this oracle, verifies the answer on it and reports it.
// Exits 0 when the tuned gains meet both requirements.
#include <flextune/tune/tune.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>

namespace {

// The plant and the step task (SI units).
struct TwoMassDrive {
  double motor_inertia_kg_m2 = 0.01;
  double load_inertia_kg_m2 = 0.02;
  double shaft_stiffness_N_m_per_rad = 5.0;  // a flexible mode near 27 rad/s
  double shaft_damping_N_m_s_per_rad = 0.002;
  double motor_damping_N_m_s_per_rad = 0.01;
  double torque_constant_N_m_per_V = 0.1;
  double max_abs_command_V = 12.0;  // the amplifier saturates
  double reference_rad = 1.0;       // the step
  double t_final_s = 5.0;
  double step_s = 1e-4;
};

struct Response {
  double itae_rad_s2 = 0;  // ∫ t |r − θ_load| dt
  double overshoot_percent = 0;
  double peak_shaft_torque_N_m = 0;
  bool finite = true;
  bool settled = false;  // inside ±2 % of r at the end and after
};

Response simulate(const TwoMassDrive& p, double kp, double kd) {
  using State = std::array<double, 4>;  // θ_motor, ω_motor, θ_load, ω_load
  const auto rate = [&](const State& s) {
    const double u = std::clamp(kp * (p.reference_rad - s[2]) - kd * s[1], -p.max_abs_command_V,
                                p.max_abs_command_V);
    const double shaft = p.shaft_stiffness_N_m_per_rad * (s[0] - s[2]) +
                         p.shaft_damping_N_m_s_per_rad * (s[1] - s[3]);
    return State{s[1],
                 (p.torque_constant_N_m_per_V * u - shaft - p.motor_damping_N_m_s_per_rad * s[1]) /
                     p.motor_inertia_kg_m2,
                 s[3], shaft / p.load_inertia_kg_m2};
  };
  Response out;
  State x{0, 0, 0, 0};
  const int steps = static_cast<int>(std::lround(p.t_final_s / p.step_s));
  const double h = p.step_s;
  double last_outside_s = 0;
  for (int i = 1; i <= steps; ++i) {
    const auto axpy = [](const State& a, double c, const State& b) {
      return State{a[0] + c * b[0], a[1] + c * b[1], a[2] + c * b[2], a[3] + c * b[3]};
    };
    const State k1 = rate(x), k2 = rate(axpy(x, h / 2, k1)), k3 = rate(axpy(x, h / 2, k2)),
                k4 = rate(axpy(x, h, k3));
    for (int j = 0; j < 4; ++j) x[j] += h / 6 * (k1[j] + 2 * k2[j] + 2 * k3[j] + k4[j]);
    const double t = i * h, e = p.reference_rad - x[2];
    if (!std::isfinite(e)) {
      out.finite = false;
      return out;
    }
    out.itae_rad_s2 += t * std::fabs(e) * h;
    out.overshoot_percent = std::max(out.overshoot_percent, -e / p.reference_rad * 100);
    out.peak_shaft_torque_N_m = std::max(out.peak_shaft_torque_N_m,
                                         std::fabs(p.shaft_stiffness_N_m_per_rad * (x[0] - x[2])));
    if (std::fabs(e) > 0.02 * std::fabs(p.reference_rad)) last_outside_s = t;
  }
  out.settled = last_outside_s < p.t_final_s;
  return out;
}

// The objective tune() sees: J = ITAE at (Kp, Kd), and this plant's requirement metrics.
class TwoMassObjective final : public flextune::tune::Objective {
 public:
  explicit TwoMassObjective(TwoMassDrive plant)
      : Objective({"kp", "kd"}, {"load_overshoot_percent", "peak_shaft_torque_N_m"}),
        plant_(plant) {}

  // Thread-safe: no state but the counter, which is atomic.
  flextune::tune::Evaluation evaluate(const double* gains) const override {
    count();
    const Response r = simulate(plant_, gains[0], gains[1]);
    flextune::tune::Evaluation e;
    if (!r.finite) {
      e.objective = std::numeric_limits<double>::infinity();
      e.requirement_values = {std::numeric_limits<double>::quiet_NaN(),
                              std::numeric_limits<double>::quiet_NaN()};
      e.reason = "diverged";
      return e;
    }
    e.objective = r.itae_rad_s2;
    e.requirement_values = {r.overshoot_percent, r.peak_shaft_torque_N_m};
    // Like flextune's oracle: only a settled run is a candidate.
    e.feasible = r.settled;
    e.unsettled = !r.settled;
    e.reason = r.settled ? "" : "the load is outside the 2 % band at the end";
    return e;
  }

 private:
  TwoMassDrive plant_;
};

}  // namespace

int main() {
  const TwoMassObjective objective{TwoMassDrive{}};

  flextune::tune::TuneRequest request;
  request.custom_oracle = &objective;
  request.gains = {"kp", "kd"};  // must equal the objective's gain_names()
  request.lower = {0.5, 0.05};   // Kp in V/rad, Kd in V s/rad
  request.upper = {40.0, 4.0};
  request.requirements = {{"load_overshoot_percent", 5.0}, {"peak_shaft_torque_N_m", 0.6}};
  request.strategy = flextune::tune::Strategy::oracle;  // no network trained for this plant
  request.oracle_budget = 80;

  const flextune::tune::TuneSummary summary = flextune::tune::tune(request);
  std::printf("%s", summary.full_report().c_str());
  return summary.feasible ? 0 : 1;
}
