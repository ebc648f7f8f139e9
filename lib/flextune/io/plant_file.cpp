#include <flextune/io/json_file.hpp>
#include <flextune/io/plant_file.hpp>

#include <cstdint>
#include <limits>
#include <optional>
#include <stdexcept>

namespace flextune::io {
namespace {

struct Field {
  const char* key;
  double plant::ArmParams::*member;
};
constexpr Field kFields[] = {
    {"L", &plant::ArmParams::link_length_m},
    {"EI", &plant::ArmParams::flexural_rigidity_N_m2},
    {"rho", &plant::ArmParams::mass_per_length_kg_m},
    {"Jh", &plant::ArmParams::hub_inertia_kg_m2},
    {"bv", &plant::ArmParams::hub_damping_N_m_s},
    {"ku", &plant::ArmParams::torque_gain_N_m_per_V},
    {"Mt", &plant::ArmParams::payload_mass_kg},
    {"Jt", &plant::ArmParams::payload_inertia_kg_m2},
    {"zeta", &plant::ArmParams::modal_damping_ratio},
};

}  // namespace

void apply_plant_json(const nlohmann::json& j, const std::string& source,
                      plant::ArmParams& params) {
  if (!j.is_object()) throw std::invalid_argument(source + ": plant must be a JSON object");
  for (const auto& [key, value] : j.items()) {
    bool known = false;
    for (const Field& f : kFields) {
      if (key == f.key) {
        params.*f.member = require_number(j, key, source);
        known = true;
      }
    }
    if (key == "N") {
      // An integer beyond int's range would wrap into the valid range on conversion; 3.0
      // or 3e0 is 3, as in a study file.
      const std::optional<std::int64_t> n = json_integer(value);
      if (!n || *n < std::numeric_limits<int>::min() || *n > std::numeric_limits<int>::max()) {
        throw std::invalid_argument(source + ": 'N' must be an integer, not " + value.dump());
      }
      params.modes = static_cast<int>(*n);
      known = true;
    }
    if (!known) {
      throw std::invalid_argument(source + ": unknown plant parameter '" + key +
                                  "' (expected L, EI, rho, Jh, bv, ku, Mt, Jt, zeta, N)");
    }
  }
}

nlohmann::json plant_json(const plant::ArmParams& params) {
  nlohmann::json j;
  for (const Field& f : kFields) j[f.key] = params.*f.member;
  j["N"] = params.modes;
  return j;
}

}  // namespace flextune::io
