#include <flextune/adaptive/assumptions.hpp>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace flextune::adaptive {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

Eigen::VectorXd singular_values(const Eigen::MatrixXd& m) {
  if (m.size() == 0) return Eigen::VectorXd();
  return Eigen::JacobiSVD<Eigen::MatrixXd>(m).singularValues();
}

int numerical_rank(const Eigen::MatrixXd& m, double tolerance) {
  const Eigen::VectorXd s = singular_values(m);
  if (s.size() == 0 || s(0) == 0.0) return 0;
  int rank = 0;
  for (Eigen::Index i = 0; i < s.size(); ++i) {
    if (s(i) > tolerance * s(0)) ++rank;
  }
  return rank;
}

Eigen::VectorXcd eigenvalues(const Eigen::MatrixXd& m) {
  if (m.size() == 0) return Eigen::VectorXcd();
  Eigen::EigenSolver<Eigen::MatrixXd> solver(m, false);
  if (solver.info() != Eigen::Success) {
    throw std::runtime_error("eigenvalue computation did not converge for a " + size_text(m) +
                             " matrix");
  }
  Eigen::VectorXcd v = solver.eigenvalues();
  // Ascending real part, then imaginary part, so reports and tests are reproducible.
  std::sort(v.data(), v.data() + v.size(), [](const auto& a, const auto& b) {
    return a.real() != b.real() ? a.real() < b.real() : a.imag() < b.imag();
  });
  return v;
}

double relative_asymmetry(const Eigen::MatrixXd& g) {
  const double norm = g.norm();
  return norm == 0.0 ? 0.0 : (g - g.transpose()).norm() / norm;
}

double min_symmetric_eigenvalue(const Eigen::MatrixXd& g) {
  const Eigen::MatrixXd sym = 0.5 * (g + g.transpose());
  return Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(sym, Eigen::EigenvaluesOnly)
      .eigenvalues()
      .minCoeff();
}

bool symmetric_positive_definite(const Eigen::MatrixXd& g, double asymmetry,
                                 double min_sym_eigenvalue, const CheckOptions& o) {
  // Positive relative to the matrix's own size, so round-off never passes as definite.
  return asymmetry <= o.symmetry_tolerance &&
         min_sym_eigenvalue > o.rank_tolerance * std::max(g.norm(), 1e-300);
}

Eigen::MatrixXd rosenbrock(const LinearPlant& p) {
  const int n = p.states(), m = p.outputs();
  Eigen::MatrixXd r = Eigen::MatrixXd::Zero(n + m, n + m);
  r.topLeftCorner(n, n) = p.A;
  r.topRightCorner(n, m) = p.B;
  r.bottomLeftCorner(m, n) = p.C;
  return r;
}

// Uniform relative degree r (CA^k B = 0 for k < r−1, CA^{r−1}B invertible), 0 otherwise.
int uniform_relative_degree(const LinearPlant& p, const CheckOptions& o) {
  const int n = p.states();
  const double scale_cb = p.C.norm() * p.B.norm();
  Eigen::MatrixXd ca = p.C;  // C A^k
  double a_power_norm = 1.0;
  for (int r = 1; r <= n; ++r) {
    const Eigen::MatrixXd g = ca * p.B;
    if (g.norm() > o.zero_tolerance * scale_cb * a_power_norm) {
      const Eigen::VectorXd s = singular_values(g);
      return s(s.size() - 1) > o.rank_tolerance * s(0) ? r : 0;
    }
    ca = ca * p.A;
    a_power_norm *= std::max(p.A.norm(), 1.0);
  }
  return 0;
}

}  // namespace

std::string format_matrix(const Eigen::MatrixXd& m) {
  std::ostringstream out;
  out.precision(6);
  out << "[";
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    out << (i ? ", [" : "[");
    for (Eigen::Index j = 0; j < m.cols(); ++j) out << (j ? ", " : "") << m(i, j);
    out << "]";
  }
  out << "]";
  return out.str();
}

std::string format_complex(const Eigen::VectorXcd& v) {
  std::ostringstream out;
  out.precision(6);
  out << "[";
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    out << (i ? ", " : "") << v(i).real();
    if (v(i).imag() != 0.0) out << (v(i).imag() < 0 ? "-" : "+") << std::fabs(v(i).imag()) << "i";
  }
  out << "]";
  return out.str();
}

Eigen::VectorXcd invariant_zeros_qz(const LinearPlant& plant_in, const CheckOptions& o) {
  const LinearPlant p = plant_in.completed();
  const int n = p.states(), m = p.outputs();
  const Eigen::MatrixXd r = rosenbrock(p);
  Eigen::MatrixXd e = Eigen::MatrixXd::Zero(n + m, n + m);
  e.topLeftCorner(n, n).setIdentity();
  Eigen::GeneralizedEigenSolver<Eigen::MatrixXd> solver(r, e, false);
  if (solver.info() != Eigen::Success) {
    throw std::runtime_error("QZ of the Rosenbrock pencil did not converge");
  }
  // Infinite eigenvalues come out with β at round-off level; the finite ones have |α/β|
  // within a few orders of magnitude of ‖R‖.
  const double limit = std::max(r.norm(), 1.0) / o.rank_tolerance;
  std::vector<std::complex<double>> finite;
  for (Eigen::Index i = 0; i < n + m; ++i) {
    const std::complex<double> alpha = solver.alphas()(i);
    const double beta = solver.betas()(i);
    if (std::abs(beta) * limit > std::abs(alpha)) finite.push_back(alpha / beta);
  }
  Eigen::VectorXcd z(static_cast<Eigen::Index>(finite.size()));
  for (std::size_t i = 0; i < finite.size(); ++i) z(static_cast<Eigen::Index>(i)) = finite[i];
  std::sort(z.data(), z.data() + z.size(), [](const auto& a, const auto& b) {
    return a.real() != b.real() ? a.real() < b.real() : a.imag() < b.imag();
  });
  return z;
}

AssumptionReport check_assumptions(const LinearPlant& plant_in, const ReferenceModel& ref_in,
                                   const CheckOptions& o) {
  const LinearPlant p = plant_in.completed();
  const ReferenceModel ref = ref_in.completed(p.outputs());
  const int n = p.states(), m = p.outputs(), n_m = ref.states();

  AssumptionReport rep;
  rep.states = n;
  rep.outputs = m;
  rep.reference_states = n_m;

  // Assumption 1.
  const Eigen::MatrixXd r = rosenbrock(p);
  const Eigen::VectorXd r_sv = singular_values(r);
  rep.rosenbrock_rank = numerical_rank(r, o.rank_tolerance);
  rep.rosenbrock_min_singular_value = r_sv(r_sv.size() - 1);
  rep.reference_eigenvalues = eigenvalues(ref.A_M);
  rep.min_abs_product_minus_one = std::numeric_limits<double>::quiet_NaN();
  bool product_ok = false;
  if (rep.rosenbrock_rank == n + m) {
    const Eigen::MatrixXd r_inv = r.fullPivLu().inverse();
    rep.m11_eigenvalues = eigenvalues(r_inv.topLeftCorner(n, n));
    double min_distance = kInf;
    for (Eigen::Index i = 0; i < rep.m11_eigenvalues.size(); ++i) {
      for (Eigen::Index j = 0; j < rep.reference_eigenvalues.size(); ++j) {
        min_distance = std::min(
            min_distance, std::abs(rep.m11_eigenvalues(i) * rep.reference_eigenvalues(j) - 1.0));
      }
    }
    rep.min_abs_product_minus_one = min_distance;
    product_ok = min_distance > o.product_tolerance;
  }
  rep.assumption1 = rep.rosenbrock_rank == n + m && product_ok;

  // Assumption 2.
  Eigen::MatrixXd obs(2 * m, n_m);
  obs << ref.C_M, ref.C_M * ref.A_M;
  rep.reference_observability_rank = numerical_rank(obs, o.rank_tolerance);
  rep.assumption2 = rep.reference_observability_rank == n_m;

  // Assumption 3.
  rep.relative_degree = uniform_relative_degree(p, o);
  if (rep.relative_degree > 0) {
    const int rd = rep.relative_degree;
    Eigen::MatrixXd observability(rd * m, n);  // [C; CA; …; CA^{r−1}]
    Eigen::MatrixXd ca = p.C;
    for (int k = 0; k < rd; ++k) {
      observability.middleRows(k * m, m) = ca;
      if (k + 1 < rd) ca = ca * p.A;
    }
    // ca = C A^{r−1}; the input that holds y^{(r)} = 0 gives A_cl.
    const Eigen::MatrixXd decoupling = ca * p.B;
    const Eigen::MatrixXd a_cl = p.A - p.B * decoupling.partialPivLu().solve(ca * p.A);
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(observability, Eigen::ComputeFullV);
    const int rank = numerical_rank(observability, o.rank_tolerance);
    const Eigen::MatrixXd kernel = svd.matrixV().rightCols(n - rank);
    rep.zero_dynamics_eigenvalues = eigenvalues(kernel.transpose() * a_cl * kernel);
    rep.zero_dynamics_method = "normal form, uniform relative degree " + std::to_string(rd);
  } else {
    rep.zero_dynamics_eigenvalues = invariant_zeros_qz(p, o);
    rep.zero_dynamics_method = "QZ of the Rosenbrock pencil (relative degree not uniform)";
  }
  rep.zero_dynamics_max_real_part = -kInf;
  for (Eigen::Index i = 0; i < rep.zero_dynamics_eigenvalues.size(); ++i) {
    rep.zero_dynamics_max_real_part =
        std::max(rep.zero_dynamics_max_real_part, rep.zero_dynamics_eigenvalues(i).real());
  }
  rep.assumption3 =
      rep.zero_dynamics_max_real_part < -o.stability_margin * std::max(1.0, p.A.norm());

  // Assumption 4.
  rep.CB = p.C * p.B;
  rep.CAB = p.C * p.A * p.B;
  rep.CB_eigenvalues = eigenvalues(rep.CB);
  rep.CAB_eigenvalues = eigenvalues(rep.CAB);
  const double scale = p.C.norm() * p.B.norm();
  rep.CB_relative_norm = scale == 0.0 ? 0.0 : rep.CB.norm() / scale;
  rep.CB_zero = rep.CB_relative_norm <= o.zero_tolerance;
  rep.CB_asymmetry = relative_asymmetry(rep.CB);
  rep.CAB_asymmetry = relative_asymmetry(rep.CAB);
  rep.CB_min_symmetric_eigenvalue = min_symmetric_eigenvalue(rep.CB);
  rep.CAB_min_symmetric_eigenvalue = min_symmetric_eigenvalue(rep.CAB);
  rep.CB_symmetric_positive_definite =
      !rep.CB_zero &&
      symmetric_positive_definite(rep.CB, rep.CB_asymmetry, rep.CB_min_symmetric_eigenvalue, o);
  rep.CAB_symmetric_positive_definite =
      symmetric_positive_definite(rep.CAB, rep.CAB_asymmetry, rep.CAB_min_symmetric_eigenvalue, o);
  const bool case_a = rep.CB_zero && rep.CAB_symmetric_positive_definite;
  const bool case_b = rep.CB_symmetric_positive_definite;
  rep.assumption4 = case_a || case_b;
  rep.applicable_case = case_a ? "A" : case_b ? "B" : "none";
  return rep;
}

ControlCase case_from_plant(const LinearPlant& plant_in, const CheckOptions& o) {
  const LinearPlant p = plant_in.completed();
  const Eigen::MatrixXd cb = p.C * p.B;
  const double scale = p.C.norm() * p.B.norm();
  if (scale == 0.0 || cb.norm() <= o.zero_tolerance * scale) return ControlCase::A;
  if (symmetric_positive_definite(cb, relative_asymmetry(cb), min_symmetric_eigenvalue(cb), o)) {
    return ControlCase::B;
  }
  std::ostringstream out;
  out.precision(6);
  out << "plant: CB = " << format_matrix(cb)
      << " is neither zero (Case A) nor symmetric positive definite (Case B): eigenvalues "
      << format_complex(eigenvalues(cb))
      << ", asymmetry ||CB - CB^T||/||CB|| = " << relative_asymmetry(cb)
      << " (force a case with --case A|B to run anyway)";
  throw std::invalid_argument(out.str());
}

void check_forced_case(const LinearPlant& plant_in, ControlCase forced, const CheckOptions& o) {
  const LinearPlant p = plant_in.completed();
  const Eigen::MatrixXd cb = p.C * p.B;
  const Eigen::MatrixXd cab = p.C * p.A * p.B;
  const auto is_zero = [&](const Eigen::MatrixXd& g, double scale) {
    return scale == 0.0 || g.norm() <= o.zero_tolerance * scale;
  };
  const double scale_b = p.C.norm() * p.B.norm();
  const double scale_ab = p.C.norm() * p.A.norm() * p.B.norm();
  if (forced == ControlCase::B && is_zero(cb, scale_b)) {
    throw std::invalid_argument("case B forced on a plant with CB = " + format_matrix(cb) +
                                " = 0 (relative degree two or more: Case A's structure); "
                                "Case B needs CB symmetric positive definite");
  }
  if (forced == ControlCase::A && is_zero(cb, scale_b) && is_zero(cab, scale_ab)) {
    throw std::invalid_argument(
        "case A forced on a plant with CB = 0 and CAB = " + format_matrix(cab) +
        " = 0 (relative degree three or more); Case A needs CAB "
        "symmetric positive definite");
  }
}

std::string case_name(ControlCase c) {
  return c == ControlCase::A ? "A" : "B";
}

ControlCase parse_case(const std::string& name) {
  if (name == "A" || name == "a") return ControlCase::A;
  if (name == "B" || name == "b") return ControlCase::B;
  throw std::invalid_argument("unknown case '" + name + "' (expected A or B)");
}

namespace {

nlohmann::json complex_json(const Eigen::VectorXcd& v) {
  nlohmann::json a = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back({v(i).real(), v(i).imag()});
  return a;
}

nlohmann::json matrix_json(const Eigen::MatrixXd& m) {
  nlohmann::json a = nlohmann::json::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index j = 0; j < m.cols(); ++j) row.push_back(m(i, j));
    a.push_back(row);
  }
  return a;
}

const char* yes_no(bool holds) {
  return holds ? "holds" : "FAILS";
}

}  // namespace

std::string AssumptionReport::BriefReport() const {
  std::ostringstream out;
  out << "assumption 1: " << yes_no(assumption1) << ", 2: " << yes_no(assumption2)
      << ", 3: " << yes_no(assumption3) << ", 4: " << yes_no(assumption4)
      << "; case: " << applicable_case << (all_hold() ? "" : " (not all assumptions hold)");
  return out.str();
}

std::string AssumptionReport::FullReport() const {
  std::ostringstream out;
  out.precision(6);
  out << "plant: n = " << states << " states, m = " << outputs
      << " inputs/outputs; reference: n_M = " << reference_states << " states\n";
  out << "Assumption 1 " << yes_no(assumption1) << ": rank [[A, B], [C, 0]] = " << rosenbrock_rank
      << " (needs " << states + outputs << "), smallest singular value "
      << rosenbrock_min_singular_value << "\n";
  if (m11_eigenvalues.size() != 0) {
    out << "  eig(M11) = " << format_complex(m11_eigenvalues) << "\n";
  }
  out << "  eig(A_M) = " << format_complex(reference_eigenvalues) << "\n";
  out << "  min |lambda_i(M11) lambda_j(A_M) - 1| = " << min_abs_product_minus_one
      << " (must be nonzero)\n";
  out << "Assumption 2 " << yes_no(assumption2)
      << ": rank [C_M; C_M A_M] = " << reference_observability_rank << " (needs "
      << reference_states << ")\n";
  out << "Assumption 3 " << yes_no(assumption3) << " (minimum phase): zero dynamics by "
      << zero_dynamics_method;
  if (zero_dynamics_eigenvalues.size() == 0) {
    out << ": none (dimension n - r m = 0), so they hold trivially\n";
  } else {
    out << ", " << zero_dynamics_eigenvalues.size() << " eigenvalues "
        << format_complex(zero_dynamics_eigenvalues) << ", max real part "
        << zero_dynamics_max_real_part
        << (assumption3 ? "" : " -> not asymptotically stable: the plant is non-minimum phase")
        << "\n";
  }
  out << "Assumption 4 " << yes_no(assumption4) << ": CB = " << format_matrix(CB)
      << (CB_zero ? " (zero)" : "") << ", ||CB||/(||C|| ||B||) = " << CB_relative_norm << "\n";
  out << "  CB eigenvalues " << format_complex(CB_eigenvalues) << ", asymmetry " << CB_asymmetry
      << ", symmetric positive definite: " << (CB_symmetric_positive_definite ? "yes" : "no")
      << "\n";
  out << "  CAB = " << format_matrix(CAB) << ", eigenvalues " << format_complex(CAB_eigenvalues)
      << ", asymmetry " << CAB_asymmetry
      << ", symmetric positive definite: " << (CAB_symmetric_positive_definite ? "yes" : "no")
      << "\n";
  out << "case: " << applicable_case
      << (applicable_case == "A"   ? " (CB = 0, CAB > 0: relative degree two)"
          : applicable_case == "B" ? " (CB > 0: relative degree one)"
                                   : " (neither 4a nor 4b)")
      << "\n";
  out << "verdict: " << (all_hold() ? "all assumptions hold" : "NOT all assumptions hold") << "\n";
  return out.str();
}

nlohmann::json AssumptionReport::verdicts_json() const {
  return {{"assumption_1", assumption1}, {"assumption_2", assumption2},
          {"assumption_3", assumption3}, {"assumption_4", assumption4},
          {"all_hold", all_hold()},      {"case", applicable_case}};
}

nlohmann::json AssumptionReport::to_json() const {
  nlohmann::json j = verdicts_json();
  j["states"] = states;
  j["outputs"] = outputs;
  j["reference_states"] = reference_states;
  j["details"] = {{"assumption_1",
                   {{"holds", assumption1},
                    {"rosenbrock_rank", rosenbrock_rank},
                    {"required_rank", states + outputs},
                    {"rosenbrock_min_singular_value", rosenbrock_min_singular_value},
                    {"M11_eigenvalues", complex_json(m11_eigenvalues)},
                    {"A_M_eigenvalues", complex_json(reference_eigenvalues)},
                    {"min_abs_product_minus_one", min_abs_product_minus_one}}},
                  {"assumption_2",
                   {{"holds", assumption2},
                    {"rank", reference_observability_rank},
                    {"required_rank", reference_states}}},
                  {"assumption_3",
                   {{"holds", assumption3},
                    {"relative_degree", relative_degree},
                    {"method", zero_dynamics_method},
                    {"zero_dynamics_eigenvalues", complex_json(zero_dynamics_eigenvalues)},
                    {"max_real_part", zero_dynamics_max_real_part}}},
                  {"assumption_4",
                   {{"holds", assumption4},
                    {"CB", matrix_json(CB)},
                    {"CB_zero", CB_zero},
                    {"CB_relative_norm", CB_relative_norm},
                    {"CB_eigenvalues", complex_json(CB_eigenvalues)},
                    {"CB_asymmetry", CB_asymmetry},
                    {"CB_symmetric_positive_definite", CB_symmetric_positive_definite},
                    {"CAB", matrix_json(CAB)},
                    {"CAB_eigenvalues", complex_json(CAB_eigenvalues)},
                    {"CAB_asymmetry", CAB_asymmetry},
                    {"CAB_symmetric_positive_definite", CAB_symmetric_positive_definite}}}};
  return j;
}

}  // namespace flextune::adaptive
