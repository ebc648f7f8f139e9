// The surrogate `flextune tune` builds when no model is given: an adaptive data set from
// the oracle and a trained network (the default TrainOptions), cached on disk with its
// provenance and rebuilt when the plant, the domain or the recipe change.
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
  /// Oracle patterns of the adaptive design (surrogate/adaptive_design.hpp): 220 LHS,
  /// then two stages of 90 around the stability cliff, so that the feasibility model the
  /// tuner relies on has seen the cliff.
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
