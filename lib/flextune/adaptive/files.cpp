#include <flextune/adaptive/files.hpp>
#include <flextune/io/json_file.hpp>

#include <algorithm>
#include <cmath>
#include <set>
#include <stdexcept>

namespace flextune::adaptive {
namespace {

[[noreturn]] void fail(const std::string& source, const std::string& message) {
  throw std::invalid_argument(source + ": " + message);
}

double number_at(const nlohmann::json& v, const std::string& where, const std::string& source) {
  if (!v.is_number()) {
    fail(source, where + " must be a finite number, got " + (v.is_null() ? "null" : v.dump()));
  }
  const double x = v.get<double>();
  if (!std::isfinite(x)) fail(source, where + " must be finite");
  return x;
}

Eigen::MatrixXd matrix_at(const nlohmann::json& j, const std::string& key,
                          const std::string& source) {
  const nlohmann::json& v = j.at(key);
  if (!v.is_array() || v.empty() || !v[0].is_array()) {
    fail(source, "'" + key + "' must be a matrix, an array of rows such as [[1, 0], [0, 1]]");
  }
  const std::size_t rows = v.size(), cols = v[0].size();
  if (cols == 0) fail(source, "'" + key + "' row 0 is empty");
  Eigen::MatrixXd m(rows, cols);
  for (std::size_t i = 0; i < rows; ++i) {
    if (!v[i].is_array() || v[i].size() != cols) {
      fail(source, "'" + key + "' row " + std::to_string(i) + " has " +
                       (v[i].is_array() ? std::to_string(v[i].size()) + " entries" : "no array") +
                       ", row 0 has " + std::to_string(cols) + " (rows must be equally long)");
    }
    for (std::size_t k = 0; k < cols; ++k) {
      m(i, k) = number_at(
          v[i][k], "'" + key + "'[" + std::to_string(i) + "][" + std::to_string(k) + "]", source);
    }
  }
  return m;
}

Eigen::VectorXd vector_at(const nlohmann::json& j, const std::string& key,
                          const std::string& source) {
  const nlohmann::json& v = j.at(key);
  if (!v.is_array()) fail(source, "'" + key + "' must be an array of numbers");
  Eigen::VectorXd x(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) {
    x(i) = number_at(v[i], "'" + key + "'[" + std::to_string(i) + "]", source);
  }
  return x;
}

// A number (→ 1×1) or a matrix.
Eigen::MatrixXd scalar_or_matrix_at(const nlohmann::json& j, const std::string& key,
                                    const std::string& source) {
  if (j.at(key).is_number() || j.at(key).is_null()) {
    return Eigen::MatrixXd::Constant(1, 1, number_at(j.at(key), "'" + key + "'", source));
  }
  return matrix_at(j, key, source);
}

// A number (→ one entry) or a vector.
Eigen::VectorXd scalar_or_vector_at(const nlohmann::json& j, const std::string& key,
                                    const std::string& source) {
  if (j.at(key).is_number() || j.at(key).is_null()) {
    return Eigen::VectorXd::Constant(1, number_at(j.at(key), "'" + key + "'", source));
  }
  return vector_at(j, key, source);
}

void check_keys(const nlohmann::json& j, const std::set<std::string>& allowed,
                const std::set<std::string>& required, const std::string& what,
                const std::string& source) {
  if (!j.is_object()) fail(source, what + " must be a JSON object");
  for (const std::string& key : required) {
    if (!j.contains(key)) fail(source, "missing key '" + key + "' (" + what + ")");
  }
  for (const auto& item : j.items()) {
    const std::string& key = item.key();
    if (key == "name" || key == "description" || key == "comment") continue;
    if (allowed.count(key) == 0) {
      std::string list;
      for (const std::string& a : allowed) list += (list.empty() ? "" : ", ") + a;
      fail(source, "unknown key '" + key + "' in the " + what + " (expected " + list + ")");
    }
  }
}

// Re-raises a validation error with the file name in front.
template <typename F>
auto with_source(const std::string& source, F&& f) {
  try {
    return f();
  } catch (const std::invalid_argument& e) {
    const std::string message = e.what();
    if (message.rfind(source + ":", 0) == 0) throw;
    throw std::invalid_argument(source + ": " + message);
  }
}

nlohmann::json matrix_json(const Eigen::MatrixXd& m) {
  nlohmann::json a = nlohmann::json::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index k = 0; k < m.cols(); ++k) row.push_back(m(i, k));
    a.push_back(row);
  }
  return a;
}

nlohmann::json vector_json(const Eigen::VectorXd& v) {
  nlohmann::json a = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(v(i));
  return a;
}

}  // namespace

LinearPlant plant_from_json(const nlohmann::json& j, const std::string& source) {
  check_keys(j, {"A", "B", "C", "d_i", "d_o", "x0"}, {"A", "B", "C"}, "plant", source);
  LinearPlant p;
  p.A = matrix_at(j, "A", source);
  p.B = matrix_at(j, "B", source);
  p.C = matrix_at(j, "C", source);
  if (j.contains("d_i")) p.d_i = vector_at(j, "d_i", source);
  if (j.contains("d_o")) p.d_o = vector_at(j, "d_o", source);
  if (j.contains("x0")) p.x0 = vector_at(j, "x0", source);
  with_source(source, [&] {
    p.validate();
    return 0;
  });
  return p;
}

ReferenceModel reference_from_json(const nlohmann::json& j, const std::string& source) {
  check_keys(j, {"A_M", "B_M", "C_M", "u_M", "x_M0", "u_M_sin"}, {"A_M", "B_M", "C_M"}, "reference",
             source);
  ReferenceModel r;
  r.A_M = matrix_at(j, "A_M", source);
  r.B_M = matrix_at(j, "B_M", source);
  r.C_M = matrix_at(j, "C_M", source);
  if (j.contains("u_M")) r.u_M = vector_at(j, "u_M", source);
  if (j.contains("x_M0")) r.x_M0 = vector_at(j, "x_M0", source);
  if (j.contains("u_M_sin")) {
    const nlohmann::json& s = j.at("u_M_sin");
    const std::string where = source + ": u_M_sin";
    check_keys(s, {"amplitude", "omega_rad_s", "phase_rad"}, {"amplitude", "omega_rad_s"},
               "u_M_sin object", source);
    r.u_M_sin_amplitude = vector_at(s, "amplitude", where);
    r.u_M_sin_omega_rad_s = number_at(s.at("omega_rad_s"), "'omega_rad_s'", where);
    if (s.contains("phase_rad")) r.u_M_sin_phase_rad = vector_at(s, "phase_rad", where);
  }
  with_source(source, [&] {
    r.validate();
    return 0;
  });
  return r;
}

AdaptiveGains gains_from_json(const nlohmann::json& j, const std::string& source) {
  check_keys(j, {"gamma_I", "H1", "H2", "K_P0", "Gamma_P1", "Gamma_D1", "Gamma_P2", "Gamma_D2"}, {},
             "gains", source);
  AdaptiveGains g;
  if (j.contains("gamma_I")) g.gamma_I = number_at(j.at("gamma_I"), "'gamma_I'", source);
  if (j.contains("H1")) g.H1 = scalar_or_vector_at(j, "H1", source);
  if (j.contains("H2")) g.H2 = scalar_or_vector_at(j, "H2", source);
  if (j.contains("K_P0")) g.K_P0 = scalar_or_matrix_at(j, "K_P0", source);
  if (j.contains("Gamma_P1")) g.Gamma_P1 = scalar_or_matrix_at(j, "Gamma_P1", source);
  if (j.contains("Gamma_D1")) g.Gamma_D1 = scalar_or_matrix_at(j, "Gamma_D1", source);
  if (j.contains("Gamma_P2")) g.Gamma_P2 = scalar_or_matrix_at(j, "Gamma_P2", source);
  if (j.contains("Gamma_D2")) g.Gamma_D2 = scalar_or_matrix_at(j, "Gamma_D2", source);
  // The plant's size is not known here: check the values (positive, definite) at the
  // size the file itself implies; AdaptiveGains::resolved checks the fit to the plant.
  Eigen::Index m = 1;
  for (const Eigen::VectorXd* v : {&g.H1, &g.H2}) m = std::max(m, v->size());
  for (const Eigen::MatrixXd* k : {&g.K_P0, &g.Gamma_P1, &g.Gamma_D1, &g.Gamma_P2, &g.Gamma_D2}) {
    m = std::max(m, k->rows());
  }
  with_source(source, [&] { return g.resolved(static_cast<int>(m)); });
  return g;
}

nlohmann::json plant_to_json(const LinearPlant& p) {
  nlohmann::json j = {{"A", matrix_json(p.A)}, {"B", matrix_json(p.B)}, {"C", matrix_json(p.C)}};
  if (p.d_i.size() != 0) j["d_i"] = vector_json(p.d_i);
  if (p.d_o.size() != 0) j["d_o"] = vector_json(p.d_o);
  if (p.x0.size() != 0) j["x0"] = vector_json(p.x0);
  return j;
}

nlohmann::json reference_to_json(const ReferenceModel& r) {
  nlohmann::json j = {
      {"A_M", matrix_json(r.A_M)}, {"B_M", matrix_json(r.B_M)}, {"C_M", matrix_json(r.C_M)}};
  if (r.u_M.size() != 0) j["u_M"] = vector_json(r.u_M);
  if (r.x_M0.size() != 0) j["x_M0"] = vector_json(r.x_M0);
  if (r.u_M_sin_amplitude.size() != 0) {
    j["u_M_sin"] = {{"amplitude", vector_json(r.u_M_sin_amplitude)},
                    {"omega_rad_s", r.u_M_sin_omega_rad_s}};
    if (r.u_M_sin_phase_rad.size() != 0)
      j["u_M_sin"]["phase_rad"] = vector_json(r.u_M_sin_phase_rad);
  }
  return j;
}

nlohmann::json gains_to_json(const AdaptiveGains& g) {
  nlohmann::json j = {{"gamma_I", g.gamma_I}};
  auto put_vector = [&](const char* key, const Eigen::VectorXd& v) {
    if (v.size() != 0) j[key] = vector_json(v);
  };
  auto put_matrix = [&](const char* key, const Eigen::MatrixXd& m) {
    if (m.size() == 1) {
      j[key] = m(0, 0);
    } else if (m.size() != 0) {
      j[key] = matrix_json(m);
    }
  };
  put_vector("H1", g.H1);
  put_vector("H2", g.H2);
  put_matrix("K_P0", g.K_P0);
  put_matrix("Gamma_P1", g.Gamma_P1);
  put_matrix("Gamma_D1", g.Gamma_D1);
  put_matrix("Gamma_P2", g.Gamma_P2);
  put_matrix("Gamma_D2", g.Gamma_D2);
  return j;
}

LinearPlant read_plant_file(const std::filesystem::path& path) {
  return plant_from_json(io::read_json_file(path), path.string());
}

ReferenceModel read_reference_file(const std::filesystem::path& path) {
  return reference_from_json(io::read_json_file(path), path.string());
}

AdaptiveGains read_gains_file(const std::filesystem::path& path) {
  return gains_from_json(io::read_json_file(path), path.string());
}

}  // namespace flextune::adaptive
