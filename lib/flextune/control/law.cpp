#include <flextune/control/law.hpp>

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace flextune::control {
namespace {

void require_finite(const char* name, double value) {
  if (!std::isfinite(value)) {
    std::ostringstream out;
    out << "invalid gain " << name << " = " << value << ": must be finite";
    throw std::invalid_argument(out.str());
  }
}

}  // namespace

PdLaw::PdLaw(double kp, double kd) : kp_(kp), kd_(kd) {
  require_finite("Kp", kp);
  require_finite("Kd", kd);
}

MpidLaw::MpidLaw(const Gains& g)
    : kp_(g.kp_V_per_rad), kd_(g.kd_V_s_per_rad), kvc_(g.kvc_V_s_per_m2) {
  require_finite("Kp", kp_);
  require_finite("Kd", kd_);
  require_finite("Kvc", kvc_);
}

MpidRelayLaw::MpidRelayLaw(const Gains& g, double epsilon_rad_s)
    : kp_(g.kp_V_per_rad), kd_(g.kd_V_s_per_rad), kvc_(g.kvc_V_s_per_m2), epsilon_(epsilon_rad_s) {
  require_finite("Kp", kp_);
  require_finite("Kd", kd_);
  require_finite("Kvc", kvc_);
  if (!std::isfinite(epsilon_) || epsilon_ < 0) {
    std::ostringstream out;
    out << "invalid relay smoothing epsilon = " << epsilon_ << ": must be finite and >= 0";
    throw std::invalid_argument(out.str());
  }
}

double MpidRelayLaw::command(const Signals& s) const {
  const double sign = epsilon_ > 0 ? std::tanh(s.e_dot_rad_s / epsilon_)
                                   : (s.e_dot_rad_s > 0) - (s.e_dot_rad_s < 0);
  return kp_ * s.e_rad + kd_ * s.e_dot_rad_s + kvc_ * sign * std::fabs(s.delta_m * s.delta_dot_m_s);
}

std::vector<std::string> law_names() {
  return {"pd", "mpid", "mpid-relay"};
}

std::unique_ptr<ControlLaw> make_law(const std::string& name, const Gains& gains,
                                     double relay_epsilon_rad_s) {
  if (name == "pd") return std::make_unique<PdLaw>(gains.kp_V_per_rad, gains.kd_V_s_per_rad);
  if (name == "mpid") return std::make_unique<MpidLaw>(gains);
  if (name == "mpid-relay") return std::make_unique<MpidRelayLaw>(gains, relay_epsilon_rad_s);
  throw std::invalid_argument("unknown control law '" + name +
                              "' (expected pd, mpid or mpid-relay)");
}

}  // namespace flextune::control
