// Control laws for the step task (DESIGN §2), behind one interface a user can implement.
// A law maps the measured signals to the command u in volts; it knows nothing of the plant.
#pragma once

#include <memory>
#include <string>
#include <vector>

namespace flextune::control {

/// What a law may read at time t. e = θref − θ, ė = −θ̇ (step reference).
struct Signals {
  double t_s = 0;
  double e_rad = 0;
  double e_dot_rad_s = 0;
  double theta_rad = 0;
  double theta_dot_rad_s = 0;
  double delta_m = 0;  ///< tip deflection δ = w(L, t)
  double delta_dot_m_s = 0;
};

/// Gains of the flextune laws. Units: Kp V/rad, Kd V s/rad, Kvc V s/m².
struct Gains {
  double kp_V_per_rad = 600;
  double kd_V_s_per_rad = 400;
  double kvc_V_s_per_m2 = 0;
};

class ControlLaw {
 public:
  virtual ~ControlLaw() = default;
  /// The command u (V) before any saturation. Must be thread-safe (const, no shared state).
  virtual double command(const Signals& s) const = 0;
  /// Short identifier ("pd", "mpid", …).
  virtual std::string name() const = 0;
  /// A law with a discontinuity returns the functions whose zero crossings the
  /// integrator must stop at (an exact sign, for instance). Default: none.
  virtual int switching_function_count() const { return 0; }
  virtual void switching_functions(const Signals& /*s*/, double* /*g*/) const {}
};

/// u = Kp e + Kd ė
class PdLaw final : public ControlLaw {
 public:
  PdLaw(double kp, double kd);
  double command(const Signals& s) const override { return kp_ * s.e_rad + kd_ * s.e_dot_rad_s; }
  std::string name() const override { return "pd"; }
  Gains gains() const { return {kp_, kd_, 0.0}; }

 private:
  double kp_, kd_;
};

/// u = Kp e + Kd ė + Kvc |δ| δ̇  (flextune's reconstruction of the chapter's MPID).
/// |δ|δ̇ is continuously differentiable in the state except at δ = 0, where its second
/// derivative jumps. Stopping at every crossing was measured and did not pay: no gain in
/// accuracy at the default tolerances and ~30 % more time, so none is declared.
class MpidLaw final : public ControlLaw {
 public:
  explicit MpidLaw(const Gains& g);
  double command(const Signals& s) const override {
    return kp_ * s.e_rad + kd_ * s.e_dot_rad_s +
           kvc_ * (s.delta_m < 0 ? -s.delta_m : s.delta_m) * s.delta_dot_m_s;
  }
  std::string name() const override { return "mpid"; }
  Gains gains() const { return {kp_, kd_, kvc_}; }

 private:
  double kp_, kd_, kvc_;
};

/// u = Kp e + Kd ė + Kvc sgn(ė) |δ δ̇|, sgn smoothed as tanh(ė/ε); ε = 0 is the exact
/// sign, with ė = 0 reported as a switching function so the integrator stops there.
class MpidRelayLaw final : public ControlLaw {
 public:
  MpidRelayLaw(const Gains& g, double epsilon_rad_s = 1e-3);
  double command(const Signals& s) const override;
  std::string name() const override { return "mpid-relay"; }
  int switching_function_count() const override { return epsilon_ == 0.0 ? 1 : 0; }
  void switching_functions(const Signals& s, double* g) const override { g[0] = s.e_dot_rad_s; }

 private:
  double kp_, kd_, kvc_, epsilon_;
};

/// Names accepted by make_law.
std::vector<std::string> law_names();

/// Builds "pd", "mpid" or "mpid-relay"; throws std::invalid_argument on an unknown
/// name or non-finite gains.
std::unique_ptr<ControlLaw> make_law(const std::string& name, const Gains& gains,
                                     double relay_epsilon_rad_s = 1e-3);

}  // namespace flextune::control
