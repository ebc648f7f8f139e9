// The box of inputs a data set samples and a surrogate is valid on (DESIGN §5).
// A domain is a list of named variables with closed ranges; the arm's default is the
// five inputs of the chapter's network, in the units of the CSV columns.
#pragma once

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace flextune::data {

struct Variable {
  std::string name;  ///< CSV column, e.g. "kvc"
  double lower = 0;  ///< inclusive
  double upper = 1;  ///< inclusive, > lower
  std::string unit;  ///< for messages and provenance, e.g. "V s/m^2"
};

struct Domain {
  std::vector<Variable> variables;

  /// θref [5, 25] deg, Mt [0.25, 0.5] kg, Kp [300, 800] V/rad, Kd [100, 400] V s/rad,
  /// Kvc [0, 1e6] V s/m², named theta_ref_deg, payload_kg, kp, kd, kvc.
  static Domain arm_default();

  std::size_t size() const { return variables.size(); }
  std::vector<std::string> names() const;
  /// Index of a variable by name; throws std::invalid_argument naming it.
  std::size_t index(const std::string& name) const;

  /// Throws std::invalid_argument naming the variable whose range is empty or non-finite.
  void validate() const;
  /// True when x (size() values) lies in the box; otherwise `why` (if given) names the
  /// first variable outside, its value and its range.
  bool contains(const double* x, std::string* why) const;

  /// A point of the unit box [0, 1]^size() in physical units, and back.
  std::vector<double> from_unit(const std::vector<double>& u) const;
  std::vector<double> to_unit(const std::vector<double>& x) const;

  /// {"theta_ref_deg": [5, 25], ...} in variable order.
  nlohmann::json to_json() const;
  /// Overrides ranges from a JSON object {name: [lower, upper]}; an unknown name, a
  /// malformed range or an empty range is an error naming `source` and the variable.
  void apply_json(const nlohmann::json& j, const std::string& source);
  /// A domain from to_json()'s format, variables in the object's order of `names`.
  static Domain from_json(const nlohmann::json& j, const std::vector<std::string>& names,
                          const std::string& source);

  bool operator==(const Domain& other) const;
};

}  // namespace flextune::data
