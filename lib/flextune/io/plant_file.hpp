// The plant as JSON: an object of DESIGN §1 symbols (L, EI, rho, Jh, bv, ku, Mt, Jt, zeta,
// N), each overriding a field of plant::ArmParams. Read by `--plant plant.json` and by the
// "plant" key of a study file; written into provenance records.
#pragma once

#include <flextune/plant/arm.hpp>

#include <nlohmann/json.hpp>

#include <string>

namespace flextune::io {

/// Applies a JSON object of DESIGN symbols to `params`. A non-object, an unknown key, a
/// value that is not a finite number (N: not an integer) is std::invalid_argument naming
/// `source`, the key and the value. Ranges are ArmParams::validate()'s (not checked here).
void apply_plant_json(const nlohmann::json& j, const std::string& source, plant::ArmParams& params);

/// The parameters as a JSON object of DESIGN symbols.
nlohmann::json plant_json(const plant::ArmParams& params);

}  // namespace flextune::io
