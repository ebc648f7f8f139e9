#include <flextune/adaptive/systems.hpp>

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace flextune::adaptive {

std::string size_text(const Eigen::MatrixXd& m) {
  return std::to_string(m.rows()) + "x" + std::to_string(m.cols());
}

void require_finite(const Eigen::MatrixXd& m, const std::string& name, const std::string& what) {
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    for (Eigen::Index j = 0; j < m.cols(); ++j) {
      if (!std::isfinite(m(i, j))) {
        std::ostringstream out;
        out << what << ": " << name << "(" << i << "," << j << ") = " << m(i, j)
            << " is not finite";
        throw std::invalid_argument(out.str());
      }
    }
  }
}

namespace {

[[noreturn]] void fail(const std::string& what, const std::string& message) {
  throw std::invalid_argument(what + ": " + message);
}

void require_length(const Eigen::VectorXd& v, Eigen::Index length, const std::string& name,
                    const std::string& rule, const std::string& what) {
  if (v.size() != 0 && v.size() != length) {
    fail(what, name + " has " + std::to_string(v.size()) + " entries, expected " +
                   std::to_string(length) + " (" + rule + ")");
  }
  require_finite(v, name, what);
}

Eigen::VectorXd or_zero(const Eigen::VectorXd& v, Eigen::Index length) {
  return v.size() == 0 ? Eigen::VectorXd::Zero(length) : v;
}

}  // namespace

void LinearPlant::validate() const {
  const std::string what = "plant";
  if (A.rows() == 0) fail(what, "A is empty");
  if (A.rows() != A.cols()) fail(what, "A must be square, got " + size_text(A));
  const Eigen::Index n = A.rows();
  if (B.cols() == 0 || B.rows() != n) {
    fail(what, "B is " + size_text(B) + " but A is " + size_text(A) + " (B needs " +
                   std::to_string(n) + " rows and at least one column)");
  }
  if (C.rows() == 0 || C.cols() != n) {
    fail(what, "C is " + size_text(C) + " but A is " + size_text(A) + " (C needs " +
                   std::to_string(n) + " columns and at least one row)");
  }
  if (C.rows() != B.cols()) {
    fail(what, "C is " + size_text(C) + " and B is " + size_text(B) +
                   ": the adaptive PID needs a square system (as many outputs, rows of C, as "
                   "inputs, columns of B)");
  }
  require_finite(A, "A", what);
  require_finite(B, "B", what);
  require_finite(C, "C", what);
  require_length(d_i, n, "d_i", "one per state", what);
  require_length(d_o, C.rows(), "d_o", "one per output", what);
  require_length(x0, n, "x0", "one per state", what);
}

LinearPlant LinearPlant::completed() const {
  validate();
  LinearPlant p = *this;
  p.d_i = or_zero(d_i, states());
  p.d_o = or_zero(d_o, outputs());
  p.x0 = or_zero(x0, states());
  return p;
}

Eigen::VectorXd ReferenceModel::input(double t_s) const {
  Eigen::VectorXd u = u_M;
  if (u_M_sin_amplitude.size() != 0) {
    for (Eigen::Index k = 0; k < u.size(); ++k) {
      const double phase = u_M_sin_phase_rad.size() != 0 ? u_M_sin_phase_rad(k) : 0.0;
      u(k) += u_M_sin_amplitude(k) * std::sin(u_M_sin_omega_rad_s * t_s + phase);
    }
  }
  return u;
}

void ReferenceModel::validate(int plant_outputs) const {
  const std::string what = "reference";
  if (A_M.rows() == 0) fail(what, "A_M is empty");
  if (A_M.rows() != A_M.cols()) fail(what, "A_M must be square, got " + size_text(A_M));
  const Eigen::Index n = A_M.rows();
  if (B_M.cols() == 0 || B_M.rows() != n) {
    fail(what, "B_M is " + size_text(B_M) + " but A_M is " + size_text(A_M) + " (B_M needs " +
                   std::to_string(n) + " rows and at least one column)");
  }
  if (C_M.rows() == 0 || C_M.cols() != n) {
    fail(what, "C_M is " + size_text(C_M) + " but A_M is " + size_text(A_M) + " (C_M needs " +
                   std::to_string(n) + " columns and at least one row)");
  }
  if (plant_outputs >= 0 && C_M.rows() != plant_outputs) {
    fail(what, "C_M is " + size_text(C_M) + " but the plant has " + std::to_string(plant_outputs) +
                   " outputs (C_M needs one row per output)");
  }
  require_finite(A_M, "A_M", what);
  require_finite(B_M, "B_M", what);
  require_finite(C_M, "C_M", what);
  require_length(u_M, B_M.cols(), "u_M", "one per column of B_M", what);
  require_length(u_M_sin_amplitude, B_M.cols(), "u_M_sin amplitude", "one per column of B_M", what);
  require_length(u_M_sin_phase_rad, B_M.cols(), "u_M_sin phase_rad", "one per column of B_M", what);
  if (u_M_sin_phase_rad.size() != 0 && u_M_sin_amplitude.size() == 0) {
    fail(what, "u_M_sin phase_rad is given without an amplitude");
  }
  if (!std::isfinite(u_M_sin_omega_rad_s) || u_M_sin_omega_rad_s < 0) {
    std::ostringstream out;
    out << "u_M_sin omega_rad_s = " << u_M_sin_omega_rad_s << " must be finite and >= 0";
    fail(what, out.str());
  }
  require_length(x_M0, n, "x_M0", "one per reference state", what);
}

ReferenceModel ReferenceModel::completed(int plant_outputs) const {
  validate(plant_outputs);
  ReferenceModel r = *this;
  r.u_M = or_zero(u_M, inputs());
  r.x_M0 = or_zero(x_M0, states());
  return r;
}

}  // namespace flextune::adaptive
