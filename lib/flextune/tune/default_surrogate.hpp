// The surrogate `flextune tune` builds when no model is given: a data set from the
// oracle and a trained network, cached on disk with its provenance and rebuilt when the
// plant, the domain or the recipe change.
#pragma once

#include <flextune/data/domain.hpp>
#include <flextune/plant/arm.hpp>
#include <flextune/surrogate/model.hpp>

#include <filesystem>
#include <functional>
#include <string>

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

DefaultSurrogate default_surrogate(const DefaultSurrogateOptions& options);

}  // namespace flextune::tune
