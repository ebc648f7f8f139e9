#include <flextune/plant/arm.hpp>
#include <flextune/plant/mode_shapes.hpp>
#include <flextune/util/number_text.hpp>

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace flextune::plant {
namespace {

std::string describe(const char* name, double value, const char* rule) {
  std::ostringstream out;
  out.precision(10);
  out << "invalid arm parameter " << name << " = " << value << ": must be " << rule;
  return out.str();
}

}  // namespace

std::string ArmParams::validation_error() const {
  // Upper bounds (and lower ones for the positive symbols) span everything from a
  // millimetre beam to a 100 m crane boom, with margin; within them every product the
  // assembly forms (Mt L², EI/L³ β⁴, their ratios in the eigenproblem) stays many orders
  // inside double range. Beyond them a value is a typo, and would otherwise surface as a
  // failed eigenproblem or a diverged run naming no parameter.
  struct Rule {
    const char* name;
    double value;
    bool zero_allowed;
    double min_positive, max;
  };
  const Rule rules[] = {
      {"L (link length, m)", link_length_m, false, 1e-3, 100.0},
      {"EI (flexural rigidity, N m^2)", flexural_rigidity_N_m2, false, 1e-6, 1e9},
      {"rho (mass per length, kg/m)", mass_per_length_kg_m, false, 1e-6, 1e4},
      {"Jh (hub inertia, kg m^2)", hub_inertia_kg_m2, false, 1e-9, 1e6},
      {"bv (hub viscous damping, N m s/rad)", hub_damping_N_m_s, true, 0.0, 1e6},
      {"ku (torque gain, N m/V)", torque_gain_N_m_per_V, false, 1e-9, 1e4},
      {"Mt (payload mass, kg)", payload_mass_kg, true, 0.0, 1e4},
      {"Jt (payload inertia, kg m^2)", payload_inertia_kg_m2, true, 0.0, 1e6},
      {"zeta (modal damping ratio)", modal_damping_ratio, true, 0.0, 1.0},
  };
  for (const Rule& r : rules) {
    if (!std::isfinite(r.value)) return describe(r.name, r.value, "finite");
    if (r.zero_allowed ? r.value < 0.0 : r.value <= 0.0) {
      return describe(r.name, r.value, r.zero_allowed ? "non-negative" : "positive");
    }
    if (!r.zero_allowed && r.value < r.min_positive) {
      return describe(r.name, r.value, ("at least " + util::number_text(r.min_positive)).c_str());
    }
    if (r.value > r.max)
      return describe(r.name, r.value, ("at most " + util::number_text(r.max)).c_str());
  }
  if (modal_damping_ratio >= 1.0) {
    return describe("zeta (modal damping ratio)", modal_damping_ratio, "below 1");
  }
  if (modes < 1 || modes > kMaxModes) {
    return "invalid arm parameter N (retained modes) = " + std::to_string(modes) +
           ": must be between 1 and " + std::to_string(kMaxModes);
  }
  return {};
}

void ArmParams::validate() const {
  if (const std::string error = validation_error(); !error.empty()) {
    throw std::invalid_argument(error);
  }
}

double ArmModel::energy(const Eigen::VectorXd& x, const Eigen::VectorXd& x_dot) const {
  return 0.5 * x_dot.dot(mass * x_dot) + 0.5 * x.dot(stiffness * x);
}

ArmModel build_arm(const ArmParams& p) {
  p.validate();
  const int n = p.modes;
  const double L = p.link_length_m, rho = p.mass_per_length_kg_m;
  const double Mt = p.payload_mass_kg, Jt = p.payload_inertia_kg_m2;

  ArmModel model;
  model.params = p;
  model.tip_shape.resize(n);
  Eigen::VectorXd tip_slope(n);  // φ_i'(1), per unit ξ
  for (int i = 0; i < n; ++i) {
    model.tip_shape(i) = phi(i + 1, 1.0);
    tip_slope(i) = phi(i + 1, 1.0, 1);
  }

  Eigen::MatrixXd& M = model.mass;
  M = Eigen::MatrixXd::Zero(n + 1, n + 1);
  M(0, 0) = p.hub_inertia_kg_m2 + rho * L * L * L / 3.0 + Mt * L * L + Jt;
  for (int i = 0; i < n; ++i) {
    const double coupling =
        rho * L * L * first_moment(i + 1) + Mt * L * model.tip_shape(i) + Jt * tip_slope(i) / L;
    M(0, i + 1) = M(i + 1, 0) = coupling;
    for (int j = 0; j < n; ++j) {
      // ∫φ_iφ_j = δ_ij for the orthonormal bare-beam modes.
      M(i + 1, j + 1) = (i == j ? rho * L : 0.0) + Mt * model.tip_shape(i) * model.tip_shape(j) +
                        Jt * tip_slope(i) * tip_slope(j) / (L * L);
    }
  }

  // ∫φ_i''φ_j'' = β_i⁴ δ_ij (orthogonality of the bare-beam modes).
  Eigen::MatrixXd& K = model.stiffness;
  K = Eigen::MatrixXd::Zero(n + 1, n + 1);
  for (int i = 0; i < n; ++i) {
    K(i + 1, i + 1) = p.flexural_rigidity_N_m2 / (L * L * L) * std::pow(beta(i + 1), 4);
  }

  // Modal damping on the clamped-hub modes: with K_qq V = M_qq V Ω², Vᵀ M_qq V = I,
  // D_qq = M_qq V diag(2ζω) Vᵀ M_qq.
  const Eigen::MatrixXd Mqq = M.bottomRightCorner(n, n);
  const Eigen::MatrixXd Kqq = K.bottomRightCorner(n, n);
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> eig(Kqq, Mqq);
  if (eig.info() != Eigen::Success) throw std::runtime_error("clamped-hub eigenproblem failed");
  const Eigen::VectorXd omega = eig.eigenvalues().cwiseMax(0.0).cwiseSqrt();
  const Eigen::MatrixXd V = eig.eigenvectors();  // Eigen normalises to Vᵀ M_qq V = I
  model.clamped_hub_frequencies_rad_s = omega;

  Eigen::MatrixXd& D = model.damping;
  D = Eigen::MatrixXd::Zero(n + 1, n + 1);
  D(0, 0) = p.hub_damping_N_m_s;
  D.bottomRightCorner(n, n) =
      Mqq * V * (2.0 * p.modal_damping_ratio * omega).asDiagonal() * V.transpose() * Mqq;
  return model;
}

namespace {

// Frequency equation of the clamped beam with tip mass m_t and tip rotary inertia j_t,
// divided by cosh b to stay O(1): with μ = Mt/(ρL), ι = Jt/(ρL³),
//   1 + cos b cosh b + μ b (cos b sinh b − sin b cosh b)
//     − ι b³ (cosh b sin b + sinh b cos b) + μ ι b⁴ (1 − cos b cosh b) = 0.
double frequency_equation(double b, double mu, double iota) {
  const double sech = 1.0 / std::cosh(b), th = std::tanh(b);
  const double c = std::cos(b), s = std::sin(b);
  return sech + c + mu * b * (c * th - s) - iota * b * b * b * (s + th * c) +
         mu * iota * b * b * b * b * (sech - c);
}

}  // namespace

std::vector<double> exact_clamped_tip_mass_frequencies(const ArmParams& p, int count) {
  p.validate();
  const double L = p.link_length_m, rho = p.mass_per_length_kg_m;
  const double mu = p.payload_mass_kg / (rho * L);
  const double iota = p.payload_inertia_kg_m2 / (rho * L * L * L);
  const double scale = std::sqrt(p.flexural_rigidity_N_m2 / rho) / (L * L);

  // Scan for sign changes on a fine grid, then bisect each bracket to machine precision.
  // Bisection (rather than a library root finder) because the bracket is already known
  // and 60 halvings cost nothing; none of the project's dependencies offers a 1-D solver.
  std::vector<double> frequencies;
  const double step = 1e-3;
  double a = 1e-6, fa = frequency_equation(a, mu, iota);
  while (static_cast<int>(frequencies.size()) < count && a < 100.0) {
    const double b = a + step, fb = frequency_equation(b, mu, iota);
    if (fa == 0.0 || (fa < 0.0) != (fb < 0.0)) {
      double lo = a, hi = b, flo = fa;
      for (int it = 0; it < 80 && hi - lo > 1e-15 * hi; ++it) {
        const double mid = 0.5 * (lo + hi), fmid = frequency_equation(mid, mu, iota);
        if ((fmid < 0.0) == (flo < 0.0)) {
          lo = mid;
          flo = fmid;
        } else {
          hi = mid;
        }
      }
      const double root = 0.5 * (lo + hi);
      frequencies.push_back(root * root * scale);
    }
    a = b;
    fa = fb;
  }
  return frequencies;
}

}  // namespace flextune::plant
