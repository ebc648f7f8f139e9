// Options shared by several commands, parsed once, converted to SI once (degrees only
// here, at the interface).
#pragma once

#include <flextune/plant/arm.hpp>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace flextune::cli {

inline constexpr double kPi = 3.14159265358979323846;
inline double deg_to_rad(double deg) {
  return deg * kPi / 180.0;
}
inline double rad_to_deg(double rad) {
  return rad * 180.0 / kPi;
}

/// The step task and the joint gains: --theta-ref-deg, --payload-kg, --kp, --kd.
struct TaskOptions {
  double theta_ref_deg = 24.0;
  double payload_kg = 0.5;
  double kp = 600.0;
  double kd = 400.0;
};
void add_task_options(CLI::App& cmd, TaskOptions& task);

/// The arm: --plant plant.json (any subset of DESIGN §1 symbols) and --modes N.
struct PlantOptions {
  std::string plant_file;
  int modes = -1;  ///< -1: keep the plant's value
};
void add_plant_options(CLI::App& cmd, PlantOptions& plant);

/// DESIGN defaults, overridden by the plant file, then by --modes and the task's payload.
plant::ArmParams arm_params(const PlantOptions& plant, double payload_kg);

/// Applies a JSON object of DESIGN symbols (L, EI, rho, Jh, bv, ku, Mt, Jt, zeta, N) to
/// `params`; unknown keys and non-numbers are errors naming `source`.
void apply_plant_json(const nlohmann::json& j, const std::string& source, plant::ArmParams& params);
/// The parameters as a JSON object of DESIGN symbols (for provenance records).
nlohmann::json plant_json(const plant::ArmParams& params);

/// Prints a JSON object on stdout (one line, newline-terminated).
void print_json(const nlohmann::json& j);

/// Parses "0,2e5,8e5" into numbers; throws std::invalid_argument naming `option`.
std::vector<double> parse_number_list(const std::string& text, const std::string& option);

}  // namespace flextune::cli

#include <flextune/surrogate/model.hpp>

namespace flextune::cli {

/// --model FILE, or the default surrogate (built and cached on first use, progress on
/// stderr). The model must have been made for `arm` and the oracle of tune, sweep and
/// compare (surrogate::ModelUse defaults); otherwise std::invalid_argument naming the first
/// difference, or with `allow_mismatch` a warning on stderr.
surrogate::Model load_or_build_model(const std::string& model_path, const plant::ArmParams& arm,
                                     bool allow_mismatch);

/// --allow-model-mismatch, for the commands that take --model.
void add_allow_model_mismatch_flag(CLI::App& cmd, bool& allow);

/// True when stderr is a terminal (progress messages are shown only then).
bool stderr_is_terminal();

}  // namespace flextune::cli
