// JSON files of the adaptive PID (the keys are a contract; see examples/adaptive/):
//
//   plant      {"A": [[..]], "B": [[..]], "C": [[..]], "d_i": [..], "d_o": [..], "x0": [..]}
//              A, B, C required; d_i, d_o, x0 optional (zero).
//   reference  {"A_M": [[..]], "B_M": [[..]], "C_M": [[..]], "u_M": [..], "x_M0": [..],
//               "u_M_sin": {"amplitude": [..], "omega_rad_s": w, "phase_rad": [..]}}
//              A_M, B_M, C_M required; u_M, x_M0 optional (zero); u_M_sin optional
//              (u_M(t) = u_M + amplitude ∘ sin(w t + phase_rad), phase_rad optional).
//   gains      {"gamma_I": 2, "H1": [4, 4], "H2": [2, 2], "K_P0": [[1, 0], [0, 1]],
//               "Gamma_P1": 20, "Gamma_D1": 20, "Gamma_P2": 20, "Gamma_D2": 20}
//              every key optional (default as shown, sized to the plant); H1, H2 a number or
//              the diagonal; K_P0 and the Γs a number (times the identity) or a matrix.
//
// Matrices are arrays of rows, nested even for a single row or column ([[1], [2]] is
// 2x1), so a shape is never guessed; vectors are flat arrays.
// "name", "description" and "comment" are accepted and ignored; any other unknown key is
// an error (it is usually a typo). Every error names the file, the key and the problem.
#pragma once

#include <flextune/adaptive/adaptive_pid.hpp>
#include <flextune/adaptive/systems.hpp>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>

namespace flextune::adaptive {

LinearPlant plant_from_json(const nlohmann::json& j, const std::string& source);
ReferenceModel reference_from_json(const nlohmann::json& j, const std::string& source);
AdaptiveGains gains_from_json(const nlohmann::json& j, const std::string& source);

nlohmann::json plant_to_json(const LinearPlant& plant);
nlohmann::json reference_to_json(const ReferenceModel& reference);
/// The gains as written by the user (call on resolved() gains for the full form).
nlohmann::json gains_to_json(const AdaptiveGains& gains);

/// Read and validate (std::invalid_argument with the file name on any problem).
LinearPlant read_plant_file(const std::filesystem::path& path);
ReferenceModel read_reference_file(const std::filesystem::path& path);
AdaptiveGains read_gains_file(const std::filesystem::path& path);

}  // namespace flextune::adaptive
