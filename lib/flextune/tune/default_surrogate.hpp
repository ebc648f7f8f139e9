// The surrogate `flextune tune` builds when no model is given: a data set from the
// oracle and a trained network, cached on disk with its provenance and rebuilt when the
// plant, the domain or the recipe change.
//
// The cache folder is named by a hash of the whole recipe; the folder is user-writable,
// so a model found there is used only when the recipe it records equals the wanted one,
// and a data set only when its sidecar and rows are this recipe's (otherwise both are
// deleted and rebuilt, with a log message).
#pragma once

#include <flextune/data/domain.hpp>
#include <flextune/plant/arm.hpp>
#include <flextune/surrogate/model.hpp>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

namespace flextune::tune {

struct DefaultSurrogateOptions {
  plant::ArmParams arm;
  data::Domain domain = data::Domain::arm_default();
  /// LHS patterns. Not the adaptive design (surrogate/adaptive_design.hpp): that one is
  /// more accurate over the whole domain, cliff included, but spends its runs at the
  /// cliff, far from any optimum, and tunes worse (benchmarks/tune_regret, 24 random
  /// tasks, `surrogate` strategy: mean regret 8.4 % on 400 adaptive patterns, 1.4 % on 400
  /// LHS patterns with the same network).
  std::size_t patterns = 400;
  std::uint64_t seed = 1;
  /// Metrics to model beyond the criterion (data::recorded_metrics() names, e.g.
  /// settling_time_s, overshoot_percent, peak_abs_command_V); when not empty the data set
  /// records the metric columns. Each is one more committee to train.
  std::vector<std::string> outputs;
  /// The oracle the data come from: control law, horizon ts (s) and actuator limit (V,
  /// infinity: none). A model is used only for what it was made for (surrogate/model_use).
  std::string law = "mpid";
  double t_final_s = 10;
  double max_abs_command_V = std::numeric_limits<double>::infinity();
  /// $XDG_CACHE_HOME/flextune, else $HOME/.cache/flextune, else ./.flextune-cache.
  std::filesystem::path cache_dir;
  /// Progress messages (for a terminal); may be empty.
  std::function<void(const std::string&)> log;
};

struct DefaultSurrogate {
  surrogate::Model model;
  std::filesystem::path model_path;
  bool from_cache = false;
  double build_time_s = 0;
};

std::filesystem::path default_cache_dir();

/// Everything that decides the model: the data set's provenance (plant without Mt,
/// domain, design, seed, n, law, horizon, actuator limit, recorded metrics, integrator
/// settings, data format and flextune versions), the model format and every training
/// option that changes the result (the outputs and their fits among them). Throws
/// std::invalid_argument on invalid options (an output that is no recorded metric is named).
nlohmann::json default_surrogate_recipe(const DefaultSurrogateOptions& options);

/// FNV-1a, 64 bit (offset basis 0xcbf29ce484222325, prime 0x100000001b3), over bytes.
std::uint64_t fnv1a_64(std::string_view bytes);

/// The cache folder name of a recipe: fnv1a_64 of recipe.dump() (compact, keys sorted),
/// as 16 lower-case hex digits.
std::string cache_key(const nlohmann::json& recipe);

DefaultSurrogate default_surrogate(const DefaultSurrogateOptions& options);

}  // namespace flextune::tune
