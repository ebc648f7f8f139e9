// A tuning problem as data: the study file of `flextune tune --study s.json` (DESIGN §8),
// read into a TuneRequest. The file is plain JSON; every key is optional, and a key it does
// not know, a value of the wrong type or outside its rule is refused with the key's path,
// the value and the rule, never ignored. The keys, units and defaults are listed by
// study_key_reference() and in docs/interfaces.md.
#pragma once

#include <flextune/control/law.hpp>
#include <flextune/tune/default_surrogate.hpp>
#include <flextune/tune/tune.hpp>
#include <flextune/tune/uncertainty.hpp>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace flextune::tune {

struct Study {
  /// Everything the file asks for, ready for tune() but for the model (nullptr): the
  /// surrogate strategies need one (default_surrogate_options() says which to build).
  TuneRequest request;
  /// The gains before tuning, for comparison: the fixed ones as given and each tuned one
  /// at TuneRequest's default (Kp 600, Kd 400, Kvc 0) moved into its bounds.
  control::Gains untuned_gains;
  /// "uncertain" (with "uncertainty_sampling"): the set of robust tuning; empty for a
  /// nominal study. "robust": its measure (default worst case).
  UncertaintySet uncertainty;
  RobustObjectiveSpec robust;
  nlohmann::json source;    ///< the study as read
  std::string source_name;  ///< where it was read from (the path), leading every message
};

/// The top-level keys a study may hold, in the order the template lists them.
const std::vector<std::string>& study_keys();

/// Reads a study from its JSON. Throws std::invalid_argument "<source>: <key path> …"
/// naming the key, its value and the rule it breaks.
Study parse_study(const nlohmann::json& j, const std::string& source);

/// Reads and parses a study file (io::read_json_file: a missing file or malformed JSON is
/// std::invalid_argument naming the file, one that cannot be read std::runtime_error).
Study load_study(const std::filesystem::path& path);

/// An example study that loads as it is: three gains tuned under three requirements, with
/// every key but the robust ones written out at its default or a typical value.
std::string study_template();

/// What each key of a study means: unit, rule and default, one key per paragraph (the
/// explanation that goes with study_template(), which as JSON cannot hold comments).
std::string study_key_reference();

/// The request as the tuner will run it, defaults resolved, one line per item: task, plant
/// differences from the defaults, tuned and fixed gains, objective, requirements, limits,
/// strategy and budgets.
std::string describe_study(const Study& study);

/// Simulates the request's task at the tuned gains and at the untuned ones and plots both
/// (sim::plot_responses with bounds: joint angle, tip position, tip deflection, command)
/// with the settling band, the settling-time, overshoot and peak-|u| requirements and
/// u_max drawn where the study sets them. PNG or SVG by the output's extension.
void plot_study_response(const Study& study, const TuneSummary& summary,
                         const std::filesystem::path& output);

/// The default surrogate for a request: the request's plant, law, horizon and actuator
/// limit; an output for every metric beside the criterion that the objective or a
/// requirement names (in sim::all_metrics() order); a domain that holds the task and each
/// gain's bounds (or fixed value), widened from Domain::arm_default() so that a request
/// inside it naming the same metrics shares that model. Throws std::invalid_argument when
/// the request lies where the network's logarithmic inputs are undefined (θref ≤ 0,
/// Kvc ≤ −2e4) or uses a custom oracle.
DefaultSurrogateOptions default_surrogate_options(const TuneRequest& request);
/// The same, its payload range widened to hold the uncertainty set's (robust tuning).
DefaultSurrogateOptions default_surrogate_options(const TuneRequest& request,
                                                  const UncertaintySet& uncertainty);

}  // namespace flextune::tune
