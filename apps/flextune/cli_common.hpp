// Options shared by several commands, parsed once, converted to SI once (degrees only
// here, at the interface).
#pragma once

#include <flextune/plant/arm.hpp>
#include <flextune/util/units.hpp>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace flextune::cli {

// Option values: one idiom for every command. Each validator reads the option's text
// itself, whole and strictly (CLI11 would read "" as 0 and "-1" as 2^64 - 1 for an
// unsigned option), and returns a message naming the value and the rule; CLI11 puts the
// option's name in front, so the user reads "--rtol: 'nan' must be a finite number > 0".
// Every bad value is a ValidationError, which main() turns into exit code 2. Ranges that
// are the library's rules (a plant parameter, a training option) are left to the
// library's validate(), whose message names the field.

/// A finite number.
CLI::Validator finite_number();
/// A finite number > 0.
CLI::Validator positive_number();
/// A finite number >= 0.
CLI::Validator non_negative_number();
/// A finite number > 0 and <= max_s: a simulated horizon (the simulator's criterion
/// weight e^t overflows beyond 709 s, so the arm's commands pass 700).
CLI::Validator horizon_s(double max_s);
/// A decimal integer (no sign for lo >= 0, no fraction, no exponent) in [lo, hi].
CLI::Validator integer_in(std::int64_t lo, std::int64_t hi);
/// A decimal integer in the range of int (the library checks its range, naming the field).
CLI::Validator integer();
/// A decimal integer in [0, hi] for unsigned options (refuses "-1", "1e23", 2^64).
CLI::Validator unsigned_in(std::uint64_t hi);
/// Largest grid of --points: each point is one simulation (about 20 ms), so 10 000 points
/// are minutes of work and far finer than any use of a one-gain sweep.
inline constexpr int kMaxGridPoints = 10000;
/// Worker threads of dataset and train: more than this is a typo, not a machine.
inline constexpr unsigned kMaxThreads = 256;
/// The simulated horizon of the arm's commands (s).
inline constexpr double kMaxArmHorizon_s = 700.0;

/// Refuses an empty value ("" or "--opt=") for every option of `app` and its subcommands
/// that takes a value: no option of flextune gives "" a meaning.
void refuse_empty_values(CLI::App& app);

/// The subcommand names of `app`, in registration order.
std::vector<std::string> command_names(const CLI::App& app);
/// Levenshtein distance (for "did you mean" suggestions).
std::size_t edit_distance(const std::string& a, const std::string& b);
/// The candidate nearest to `word`, or "" when none is close enough to be a likely typo.
std::string nearest(const std::string& word, const std::vector<std::string>& candidates);

using util::deg_to_rad;
using util::kPi;
using util::rad_to_deg;

/// The step task and the joint gains: --theta-ref-deg, --payload-kg, --kp, --kd.
struct TaskOptions {
  double theta_ref_deg = 24.0;
  double payload_kg = 0.5;
  double kp = 600.0;
  double kd = 400.0;
};
void add_task_options(CLI::App& cmd, TaskOptions& task);

/// The arm: --plant plant.json (any subset of DESIGN §1 symbols but Mt) and --modes N.
struct PlantOptions {
  std::string plant_file;
  std::optional<int> modes;  ///< empty: keep the plant's value
};
void add_plant_options(CLI::App& cmd, PlantOptions& plant);

/// DESIGN defaults, overridden by the plant file (io::apply_plant_json), then by --modes and the
/// task's payload. A plant file holding Mt is refused: the payload is the task's (--payload-kg, or
/// the data set's payload_kg range), and a silent override would hide which one was used.
/// `payload_source` names where payload_kg came from in an error (an option, or for
/// dataset the domain's bound).
plant::ArmParams arm_params(const PlantOptions& plant, double payload_kg,
                            const std::string& payload_source = "--payload-kg");

/// Prints a JSON object on stdout (one line, newline-terminated).
void print_json(const nlohmann::json& j);

/// Parses "0,2e5,8e5" into numbers; throws std::invalid_argument naming `option`.
std::vector<double> parse_number_list(const std::string& text, const std::string& option);

}  // namespace flextune::cli

#include <flextune/surrogate/model.hpp>
#include <flextune/tune/default_surrogate.hpp>
#include <flextune/tune/tune.hpp>

namespace flextune::cli {

/// work(), its std::invalid_argument prefixed with the study's path: a refusal that comes
/// after the file was read (the default surrogate's domain, the request's own rules)
/// still starts with the file's path, as the reader's refusals do.
template <class Work>
auto in_study_terms(const std::string& study_path, Work work) {
  try {
    return work();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(study_path + ": " + e.what());
  }
}

/// The model in --model's file; std::invalid_argument when the file does not exist.
surrogate::Model load_model_file(const std::string& model_path);

/// The default surrogate `options` describe, built (or loaded from its cache) with its
/// progress on stderr when that is a terminal.
tune::DefaultSurrogate build_default_surrogate(tune::DefaultSurrogateOptions options);

/// --model FILE, or the default surrogate (built and cached on first use, progress on
/// stderr). The model must have been made for `arm` and the oracle of tune, sweep and
/// compare (surrogate::ModelUse defaults); otherwise std::invalid_argument naming the first
/// difference, or with `allow_mismatch` a warning on stderr.
surrogate::Model load_or_build_model(const std::string& model_path, const plant::ArmParams& arm,
                                     bool allow_mismatch);

/// --allow-model-mismatch, for the commands that take --model.
void add_allow_model_mismatch_flag(CLI::App& cmd, bool& allow);

/// Refuses |value| above the tuner's cap for `gain` ("kp", "kd", "kvc"; tune::gain_cap),
/// naming `option`: beyond it a simulator run's cost grows without bound.
void check_gain_cap(const std::string& option, const std::string& gain, double value);

/// True when stderr is a terminal (progress messages are shown only then).
bool stderr_is_terminal();

/// On a terminal, the learn strategy's oracle runs as a progress line on stderr
/// (TuneRequest::learn_progress), ended (and the callback removed from the request) when
/// this object goes out of scope.
class LearnProgressLine {
 public:
  explicit LearnProgressLine(tune::TuneRequest& request);
  ~LearnProgressLine();
  LearnProgressLine(const LearnProgressLine&) = delete;
  LearnProgressLine& operator=(const LearnProgressLine&) = delete;

 private:
  tune::TuneRequest& request_;
  bool shown_ = false;
};

}  // namespace flextune::cli
