// The default surrogate's cache: the same recipe is served from the cache, and a change in
// anything that changes the data (the plant, the domain, the seed, the number of patterns,
// the actuator limit) or the model (its outputs) builds a new model in another folder
// instead of reusing one made for something else.
// Small recipes (24 patterns) in a private cache folder, so this stays fast.
#include <flextune/tune/default_surrogate.hpp>

#include "check.hpp"

#include <unistd.h>
#include <filesystem>

using namespace flextune;
namespace fs = std::filesystem;

int main() {
  const fs::path dir =
      fs::temp_directory_path() / ("flextune_cache_key_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  tune::DefaultSurrogateOptions base;
  base.patterns = 24;
  base.cache_dir = dir;

  const tune::DefaultSurrogate first = tune::default_surrogate(base);
  CHECK(!first.from_cache);
  CHECK(fs::exists(first.model_path));
  CHECK(first.model_path.parent_path().parent_path() == dir);
  const tune::DefaultSurrogate again = tune::default_surrogate(base);
  CHECK(again.from_cache);
  CHECK(again.model_path == first.model_path);

  auto differs = [&](const tune::DefaultSurrogateOptions& o, const char* what) {
    const tune::DefaultSurrogate s = tune::default_surrogate(o);
    if (s.from_cache || s.model_path == first.model_path) {
      std::fprintf(stderr, "another %s reused the cached model %s\n", what,
                   s.model_path.string().c_str());
    }
    CHECK(!s.from_cache);
    CHECK(s.model_path != first.model_path);
  };
  tune::DefaultSurrogateOptions o = base;
  o.arm.hub_damping_N_m_s = 2.5;
  differs(o, "plant (bv)");
  o = base;
  o.arm.modes = 3;
  differs(o, "plant (N)");
  o = base;
  o.domain.variables.back().upper = 5e5;
  differs(o, "domain");
  o = base;
  o.seed = 2;
  differs(o, "seed");
  o = base;
  o.patterns = 25;
  differs(o, "pattern count");
  o = base;
  o.max_abs_command_V = 300;
  differs(o, "actuator limit");
  o = base;
  o.outputs = {"peak_abs_command_V"};
  differs(o, "output list");
  fs::remove_all(dir);
  return flextune_test::report();
}
