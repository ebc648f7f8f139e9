#include <flextune/data/generate.hpp>
#include <flextune/surrogate/model_use.hpp>
#include <flextune/util/number_text.hpp>

#include <stdexcept>

namespace flextune::surrogate {

namespace {

// A recorded or wanted value as the message shows it: numbers briefly, strings quoted.
std::string shown(const nlohmann::json& v) {
  if (v.is_number()) return util::number_text(v.get<double>());
  if (v.is_string()) {
    // Appended, not "'" + s + "'": g++ 12 warns falsely (-Wrestrict) on that form.
    std::string quoted(1, '\'');
    quoted += v.get<std::string>();
    quoted += '\'';
    return quoted;
  }
  return v.dump();
}

struct Field {
  const char* group;  ///< "" for a top-level key of the data provenance
  const char* key;
  const char* what;  ///< for "has no record of ..."
};

// The order in which differences are looked for (the first one is reported).
constexpr Field kFields[] = {
    {"plant", "L", "plant"},
    {"plant", "EI", "plant"},
    {"plant", "rho", "plant"},
    {"plant", "Jh", "plant"},
    {"plant", "bv", "plant"},
    {"plant", "ku", "plant"},
    {"plant", "Jt", "plant"},
    {"plant", "zeta", "plant"},
    {"plant", "N", "plant"},
    {"", "law", "law"},
    {"", "t_final_s", "horizon"},
    {"", "criterion", "criterion"},
    {"integrator", "method", "integrator settings"},
    {"integrator", "erk_table", "integrator settings"},
    {"integrator", "relative_tolerance", "integrator settings"},
    {"integrator", "absolute_tolerance", "integrator settings"},
    {"integrator", "max_steps", "integrator settings"},
    {"", "u_max_V", "actuator limit"},
};

// The value as "this run uses ..." shows it, and with what it is, as "trained for ..." does.
std::string value_text(const Field& f, const nlohmann::json& v) {
  const std::string group = f.group, key = f.key;
  if (!group.empty()) return key + " = " + shown(v);
  if (key == "t_final_s") return shown(v) + " s";
  if (key == "u_max_V") return v.is_null() ? std::string("none") : shown(v) + " V";
  return shown(v);
}

std::string described(const Field& f, const nlohmann::json& v) {
  const std::string group = f.group, key = f.key;
  if (!group.empty()) return group + " " + value_text(f, v);
  if (key == "t_final_s") return "horizon t_final_s = " + value_text(f, v);
  if (key == "u_max_V") return "actuator limit u_max_V = " + value_text(f, v);
  return key + " " + value_text(f, v);
}

}  // namespace

std::string model_mismatch(const Model& model, const ModelUse& use) {
  const std::string name = model.source().empty() ? "the model" : model.source();
  const nlohmann::json wanted = {
      {"plant", data::plant_provenance(use.arm)},
      {"law", use.law},
      {"t_final_s", use.t_final_s},
      {"criterion", data::kCriterionDescription},
      {"integrator", data::integrator_provenance(use.integrator)},
      {"u_max_V", data::actuator_limit_provenance(use.max_abs_command_V)}};
  static const nlohmann::json none;
  const auto member = [](const nlohmann::json& j, const std::string& key) -> const nlohmann::json& {
    return j.is_object() && j.contains(key) ? j[key] : none;
  };
  // As the current data set format has it: a version-1 record gains "no limit".
  const nlohmann::json recorded =
      data::upgraded_provenance(member(member(model.info(), "provenance"), "data_provenance"));
  for (const Field& f : kFields) {
    const std::string group = f.group;
    const nlohmann::json& scope = group.empty() ? recorded : member(recorded, group);
    const nlohmann::json& want = group.empty() ? wanted[f.key] : wanted[group][f.key];
    if (!scope.is_object() || !scope.contains(f.key)) {
      return name + " has no record of the " + f.what +
             " it was trained for (its data set had no provenance, or an older flextune made "
             "it)";
    }
    // Exact: the record holds the numbers it was made with, round-tripped through JSON.
    // (nlohmann compares integer and floating-point numbers by value.)
    if (scope[f.key] != want) {
      return name + " was trained for " + described(f, scope[f.key]) + ", this run uses " +
             value_text(f, want);
    }
  }
  return "";
}

std::string check_model_use(const Model& model, const ModelUse& use, bool allow_mismatch) {
  const std::string mismatch = model_mismatch(model, use);
  if (mismatch.empty()) return "";
  if (!allow_mismatch) {
    throw std::invalid_argument(mismatch + " (use --allow-model-mismatch to use it anyway)");
  }
  return mismatch + "; used anyway (--allow-model-mismatch)";
}

}  // namespace flextune::surrogate
