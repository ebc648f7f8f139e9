#include "cli_common.hpp"
#include "cli_mpi.hpp"

#include <flextune/io/json_file.hpp>
#include <flextune/io/plant_file.hpp>
#include <flextune/util/number_text.hpp>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <numeric>
#include <sstream>
#include <stdexcept>

namespace flextune::cli {

namespace {

using util::parse_double;

std::string in_quotes(const std::string& text) {
  return "'" + text + "'";
}

// A finite number with lower bound `lo` (strict or not) and upper bound `hi`; `rule` is
// how the message states it, e.g. "a finite number > 0".
CLI::Validator number_rule(double lo, bool lo_strict, double hi, const std::string& rule,
                           const std::string& description) {
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        const std::optional<double> v = parse_double(text);
        const bool ok = v && std::isfinite(*v) && (lo_strict ? *v > lo : *v >= lo) && *v <= hi;
        return ok ? std::string() : in_quotes(text) + " must be " + rule;
      },
      description);
}

}  // namespace

CLI::Validator finite_number() {
  const double inf = std::numeric_limits<double>::infinity();
  return number_rule(-inf, false, inf, "a finite number", "FINITE");
}

CLI::Validator positive_number() {
  return number_rule(0.0, true, std::numeric_limits<double>::infinity(), "a finite number > 0",
                     "> 0");
}

CLI::Validator non_negative_number() {
  return number_rule(0.0, false, std::numeric_limits<double>::infinity(), "a finite number >= 0",
                     ">= 0");
}

CLI::Validator horizon_s(double max_s) {
  const std::string max = util::number_text(max_s);
  return number_rule(0.0, true, max_s,
                     "a finite number > 0 and <= " + max +
                         " s (the criterion's weight e^t overflows beyond 709 s)",
                     "(0, " + max + "]");
}

CLI::Validator integer_in(std::int64_t lo, std::int64_t hi) {
  const std::string range = std::to_string(lo) + ".." + std::to_string(hi);
  // The whole range of int says nothing a user needs: the library states the real one.
  const bool any_int =
      lo == std::numeric_limits<int>::min() && hi == std::numeric_limits<int>::max();
  const std::string rule = any_int ? "an integer" : "an integer in " + range;
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        std::int64_t v = 0;
        const char* begin = text.data();
        const char* end = text.data() + text.size();
        const auto [ptr, ec] = std::from_chars(begin, end, v);
        const bool ok = begin != end && ec == std::errc() && ptr == end && v >= lo && v <= hi;
        return ok ? std::string() : in_quotes(text) + " must be " + rule;
      },
      any_int ? std::string("INTEGER") : "INTEGER " + range);
}

CLI::Validator integer() {
  return integer_in(std::numeric_limits<int>::min(), std::numeric_limits<int>::max());
}

CLI::Validator unsigned_in(std::uint64_t hi) {
  const std::string range = "0.." + std::to_string(hi);
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        std::uint64_t v = 0;
        const char* begin = text.data();
        const char* end = text.data() + text.size();
        // from_chars refuses a sign for unsigned types: "-1" is an error, not 2^64 - 1.
        const auto [ptr, ec] = std::from_chars(begin, end, v);
        const bool ok = begin != end && ec == std::errc() && ptr == end && v <= hi;
        return ok ? std::string() : in_quotes(text) + " must be an integer in " + range;
      },
      "INTEGER " + range);
}

void refuse_empty_values(CLI::App& app) {
  const CLI::Validator non_empty(
      [](std::string& text) -> std::string {
        return text.empty() ? "an empty value is not allowed (give one or leave the option out)"
                            : std::string();
      },
      "");
  for (CLI::Option* option : app.get_options()) {
    if (option->get_type_size_max() == 0) continue;  // a flag takes no value
    option->check(non_empty);
  }
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) {
    refuse_empty_values(*sub);
  }
}

std::vector<std::string> command_names(const CLI::App& app) {
  std::vector<std::string> names;
  for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) {
    names.push_back(sub->get_name());
  }
  return names;
}

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  std::iota(row.begin(), row.end(), std::size_t{0});
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t substitute = diagonal + (a[i - 1] == b[j - 1] ? 0 : 1);
      diagonal = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, substitute});
    }
  }
  return row[b.size()];
}

std::string nearest(const std::string& word, const std::vector<std::string>& candidates) {
  std::string best;
  std::size_t best_distance = std::string::npos;
  for (const std::string& c : candidates) {
    // A candidate that extends the word ("--theta-ref" for "--theta-ref-deg") is the
    // likeliest intent; otherwise the nearest by edit distance.
    const std::size_t d = c.rfind(word, 0) == 0 ? 0 : edit_distance(word, c);
    if (d < best_distance) {
      best_distance = d;
      best = c;
    }
  }
  // Farther than half the word is not a typo but another word.
  return best_distance <= std::max<std::size_t>(2, word.size() / 2) ? best : std::string();
}

void add_task_options(CLI::App& cmd, TaskOptions& task) {
  cmd.add_option("--theta-ref-deg", task.theta_ref_deg, "step reference (deg)")
      ->check(finite_number())
      ->capture_default_str();
  cmd.add_option("--payload-kg", task.payload_kg, "tip payload Mt (kg)")
      ->check(finite_number())
      ->capture_default_str();
  cmd.add_option("--kp", task.kp, "proportional gain Kp (V/rad)")
      ->check(finite_number())
      ->capture_default_str();
  cmd.add_option("--kd", task.kd, "derivative gain Kd (V s/rad)")
      ->check(finite_number())
      ->capture_default_str();
}

void add_plant_options(CLI::App& cmd, PlantOptions& plant) {
  cmd.add_option("--plant", plant.plant_file,
                 "JSON file with an object of plant parameters by DESIGN symbol "
                 "(L, EI, rho, Jh, bv, ku, Jt, zeta, N); the payload Mt is --payload-kg");
  // The range 1..5 is the plant's rule (ArmParams::validate names N).
  cmd.add_option_function<int>(
         "--modes", [&plant](const int& n) { plant.modes = n; }, "retained flexible modes N (1..5)")
      ->check(integer());
}

plant::ArmParams arm_params(const PlantOptions& plant, double payload_kg,
                            const std::string& payload_source) {
  plant::ArmParams params;
  if (!plant.plant_file.empty()) {
    const nlohmann::json j = io::read_json_file(plant.plant_file);
    if (j.is_object() && j.contains("Mt")) {
      throw std::invalid_argument(plant.plant_file +
                                  ": 'Mt' is not a plant parameter here: the payload is the "
                                  "task's (--payload-kg; for dataset, the domain's payload_kg)");
    }
    // One source for each value: an option replacing a file's value silently would tune
    // another plant than the file describes (a study refuses modes beside plant.N alike).
    if (plant.modes && j.is_object() && j.contains("N")) {
      throw std::invalid_argument("--modes " + std::to_string(*plant.modes) + " and " +
                                  plant.plant_file +
                                  "'s N both give the number of modes: give one");
    }
    io::apply_plant_json(j, plant.plant_file, params);
  }
  if (plant.modes) params.modes = *plant.modes;
  // The plant's rules name its symbols (EI, N, Mt); the option or file that gave the
  // value is named in front of them.
  const auto checked = [](const plant::ArmParams& p, const std::string& source) {
    try {
      p.validate();
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(source + ": " + e.what());
    }
  };
  if (plant.modes) {
    plant::ArmParams modes_only;
    modes_only.modes = *plant.modes;
    checked(modes_only, "--modes");
  }
  if (!plant.plant_file.empty()) checked(params, plant.plant_file);  // the default payload
  params.payload_mass_kg = payload_kg;
  checked(params, payload_source);
  return params;
}

void print_json(const nlohmann::json& j) {
  // NaN and infinity are not JSON: nlohmann writes them as null, which is what a
  // reader should see for "not computed" and "diverged" respectively.
  // Under mpirun, where the oracle runs went (cli_mpi.hpp), in every command's report.
  if (const nlohmann::json mpi = mpi_report(); !mpi.is_null() && j.is_object()) {
    nlohmann::json out = j;
    out.update(mpi);  // top-level, as dataset's ranks and patterns_per_rank
    std::cout << out.dump() << std::endl;
    return;
  }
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
#include <flextune/tune/tune.hpp>

#include <unistd.h>

namespace flextune::cli {

bool stderr_is_terminal() {
  return isatty(STDERR_FILENO) == 1;
}

LearnProgressLine::LearnProgressLine(tune::TuneRequest& request) : request_(request) {
  if (request.strategy != tune::Strategy::learn || !stderr_is_terminal()) return;
  request.learn_progress = [this](int runs, int budget) {
    std::fprintf(stderr, "\rflextune: learn: %d oracle evaluations (budget %d)", runs, budget);
    shown_ = true;
  };
}

LearnProgressLine::~LearnProgressLine() {
  request_.learn_progress = nullptr;
  if (shown_) std::fprintf(stderr, "\n");
}

surrogate::Model load_model_file(const std::string& model_path) {
  if (!std::filesystem::exists(model_path)) {
    throw std::invalid_argument("model file " + model_path + " does not exist");
  }
  return surrogate::Model::load(model_path);
}

tune::DefaultSurrogate build_default_surrogate(tune::DefaultSurrogateOptions options) {
  options.log = [terminal = stderr_is_terminal()](const std::string& message) {
    if (terminal) std::fprintf(stderr, "flextune: %s\n", message.c_str());
  };
  return tune::default_surrogate(options);
}

surrogate::Model load_or_build_model(const std::string& model_path, const plant::ArmParams& arm,
                                     bool allow_mismatch) {
  surrogate::Model model;
  if (!model_path.empty()) {
    model = load_model_file(model_path);
  } else {
    tune::DefaultSurrogateOptions options;
    options.arm = arm;
    model = std::move(build_default_surrogate(options).model);
  }
  surrogate::ModelUse use;
  use.arm = arm;
  const std::string warning = surrogate::check_model_use(model, use, allow_mismatch);
  if (!warning.empty()) std::fprintf(stderr, "flextune: warning: %s\n", warning.c_str());
  return model;
}

void check_gain_cap(const std::string& option, const std::string& gain, double value) {
  const double cap = tune::gain_cap(gain);
  if (std::fabs(value) > cap) {
    throw std::invalid_argument(option + " " + util::number_text(value) +
                                ": |value| must be <= " + util::number_text(cap) +
                                " (beyond it the simulator's cost grows without bound)");
  }
}

void add_allow_model_mismatch_flag(CLI::App& cmd, bool& allow) {
  cmd.add_flag(
      "--allow-model-mismatch", allow,
      "use a --model made for another plant, law, horizon, integrator or actuator limit (warns)");
}

}  // namespace flextune::cli
