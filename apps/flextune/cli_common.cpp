#include "cli_common.hpp"

#include <flextune/io/json_file.hpp>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <stdexcept>

namespace flextune::cli {

void add_task_options(CLI::App& cmd, TaskOptions& task) {
  cmd.add_option("--theta-ref-deg", task.theta_ref_deg, "step reference (deg)")
      ->capture_default_str();
  cmd.add_option("--payload-kg", task.payload_kg, "tip payload Mt (kg)")->capture_default_str();
  cmd.add_option("--kp", task.kp, "proportional gain Kp (V/rad)")->capture_default_str();
  cmd.add_option("--kd", task.kd, "derivative gain Kd (V s/rad)")->capture_default_str();
}

void add_plant_options(CLI::App& cmd, PlantOptions& plant) {
  cmd.add_option("--plant", plant.plant_file,
                 "JSON object overriding plant parameters by DESIGN symbol "
                 "(L, EI, rho, Jh, bv, ku, Jt, zeta, N)");
  cmd.add_option("--modes", plant.modes, "retained flexible modes N (1..5)");
}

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
        params.*f.member = io::require_number(j, key, source);
        known = true;
      }
    }
    if (key == "N") {
      if (!value.is_number_integer()) {
        throw std::invalid_argument(source + ": 'N' must be an integer");
      }
      params.modes = value.get<int>();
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

plant::ArmParams arm_params(const PlantOptions& plant, double payload_kg) {
  plant::ArmParams params;
  if (!plant.plant_file.empty()) {
    apply_plant_json(io::read_json_file(plant.plant_file), plant.plant_file, params);
  }
  if (plant.modes != -1) params.modes = plant.modes;
  params.payload_mass_kg = payload_kg;
  params.validate();
  return params;
}

void print_json(const nlohmann::json& j) {
  // NaN and infinity are not JSON: nlohmann writes them as null, which is what a
  // reader should see for "not computed" and "diverged" respectively.
  std::cout << j.dump() << std::endl;
}

std::vector<double> parse_number_list(const std::string& text, const std::string& option) {
  std::vector<double> values;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    double v = 0;
    const auto [ptr, ec] = std::from_chars(item.data(), item.data() + item.size(), v);
    if (item.empty() || ec != std::errc() || ptr != item.data() + item.size() ||
        !std::isfinite(v)) {
      throw std::invalid_argument(option + ": '" + item + "' is not a finite number");
    }
    values.push_back(v);
  }
  if (values.empty()) throw std::invalid_argument(option + ": expected one or more numbers");
  return values;
}

}  // namespace flextune::cli

#include <flextune/surrogate/model_use.hpp>
#include <flextune/tune/default_surrogate.hpp>

#include <unistd.h>

namespace flextune::cli {

bool stderr_is_terminal() {
  return isatty(STDERR_FILENO) == 1;
}

surrogate::Model load_or_build_model(const std::string& model_path, const plant::ArmParams& arm,
                                     bool allow_mismatch) {
  surrogate::Model model;
  if (!model_path.empty()) {
    if (!std::filesystem::exists(model_path)) {
      throw std::invalid_argument("model file " + model_path + " does not exist");
    }
    model = surrogate::Model::load(model_path);
  } else {
    tune::DefaultSurrogateOptions options;
    options.arm = arm;
    options.log = [](const std::string& message) {
      if (stderr_is_terminal()) std::fprintf(stderr, "flextune: %s\n", message.c_str());
    };
    model = std::move(tune::default_surrogate(options).model);
  }
  surrogate::ModelUse use;
  use.arm = arm;
  const std::string warning = surrogate::check_model_use(model, use, allow_mismatch);
  if (!warning.empty()) std::fprintf(stderr, "flextune: warning: %s\n", warning.c_str());
  return model;
}

void add_allow_model_mismatch_flag(CLI::App& cmd, bool& allow) {
  cmd.add_flag("--allow-model-mismatch", allow,
               "use a --model made for another plant, law, horizon or integrator (warns)");
}

}  // namespace flextune::cli
