#include <flextune/data/domain.hpp>
#include <flextune/util/number_text.hpp>

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace flextune::data {

using util::number_text;

Domain Domain::arm_default() {
  Domain d;
  d.variables = {{"theta_ref_deg", 5.0, 25.0, "deg"},
                 {"payload_kg", 0.25, 0.5, "kg"},
                 {"kp", 300.0, 800.0, "V/rad"},
                 {"kd", 100.0, 400.0, "V s/rad"},
                 {"kvc", 0.0, 1e6, "V s/m^2"}};
  return d;
}

std::vector<std::string> Domain::names() const {
  std::vector<std::string> out;
  for (const auto& v : variables) out.push_back(v.name);
  return out;
}

std::size_t Domain::index(const std::string& name) const {
  for (std::size_t i = 0; i < variables.size(); ++i) {
    if (variables[i].name == name) return i;
  }
  throw std::invalid_argument("unknown domain variable '" + name + "'");
}

void Domain::validate() const {
  if (variables.empty()) throw std::invalid_argument("domain has no variables");
  for (const auto& v : variables) {
    if (!std::isfinite(v.lower) || !std::isfinite(v.upper) || !(v.lower < v.upper)) {
      throw std::invalid_argument("domain variable '" + v.name + "' has range [" +
                                  number_text(v.lower) + ", " + number_text(v.upper) +
                                  "]: must be finite with lower < upper");
    }
  }
}

bool Domain::contains(const double* x, std::string* why) const {
  for (std::size_t i = 0; i < variables.size(); ++i) {
    const Variable& v = variables[i];
    // Written so that NaN is outside too.
    if (!(x[i] >= v.lower && x[i] <= v.upper)) {
      if (why) {
        *why = v.name + " = " + number_text(x[i]) + " is outside the domain [" +
               number_text(v.lower) + ", " + number_text(v.upper) + "]";
      }
      return false;
    }
  }
  return true;
}

nlohmann::json Domain::to_json() const {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& v : variables) j[v.name] = {v.lower, v.upper};
  return j;
}

void Domain::apply_json(const nlohmann::json& j, const std::string& source) {
  if (!j.is_object()) {
    throw std::invalid_argument(source + ": a domain must be a JSON object {name: [lower, upper]}");
  }
  // Applied to a copy, so that a rejected override leaves the domain as it was.
  Domain updated = *this;
  for (const auto& [key, value] : j.items()) {
    bool known = false;
    for (auto& v : updated.variables) {
      if (v.name != key) continue;
      known = true;
      if (!value.is_array() || value.size() != 2 || !value[0].is_number() ||
          !value[1].is_number()) {
        throw std::invalid_argument(source + ": '" + key +
                                    "' must be a range [lower, upper] of two numbers");
      }
      v.lower = value[0].get<double>();
      v.upper = value[1].get<double>();
    }
    if (!known) {
      std::string expected;
      for (const auto& v : variables) {
        if (!expected.empty()) expected += ", ";
        expected += v.name;
      }
      throw std::invalid_argument(source + ": unknown domain variable '" + key + "' (expected " +
                                  expected + ")");
    }
  }
  try {
    updated.validate();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(source + ": " + e.what());
  }
  *this = std::move(updated);
}

Domain Domain::from_json(const nlohmann::json& j, const std::vector<std::string>& names,
                         const std::string& source) {
  Domain d;
  for (const auto& name : names) {
    if (!j.is_object() || !j.contains(name)) {
      throw std::invalid_argument(source + ": domain lacks variable '" + name + "'");
    }
    d.variables.push_back({name, 0.0, 1.0, ""});
  }
  d.apply_json(j, source);
  if (j.size() != names.size()) {
    throw std::invalid_argument(source + ": domain has " + std::to_string(j.size()) +
                                " variables, expected " + std::to_string(names.size()));
  }
  return d;
}

std::vector<double> Domain::from_unit(const std::vector<double>& u) const {
  std::vector<double> x(u.size());
  for (std::size_t i = 0; i < u.size(); ++i) {
    x[i] = variables[i].lower + u[i] * (variables[i].upper - variables[i].lower);
  }
  return x;
}

std::vector<double> Domain::to_unit(const std::vector<double>& x) const {
  std::vector<double> u(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    u[i] = (x[i] - variables[i].lower) / (variables[i].upper - variables[i].lower);
  }
  return u;
}

bool Domain::operator==(const Domain& other) const {
  if (variables.size() != other.variables.size()) return false;
  for (std::size_t i = 0; i < variables.size(); ++i) {
    const auto &a = variables[i], &b = other.variables[i];
    if (a.name != b.name || a.lower != b.lower || a.upper != b.upper) return false;
  }
  return true;
}

}  // namespace flextune::data
