// The default surrogate's cache: the key is a stable hash (FNV-1a 64, pinned to values
// computed independently), it changes with everything that changes the data or the
// training and with nothing else, and what the user-writable cache folder holds is used
// only when it is this recipe's: a hand-placed model.json of another recipe and a damaged
// data set are rebuilt, with a message, not used and not refused.
#include <flextune/data/dataset.hpp>
#include <flextune/io/atomic_file.hpp>
#include <flextune/io/json_file.hpp>
#include <flextune/tune/default_surrogate.hpp>

#include "check.hpp"

#include <unistd.h>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>

using namespace flextune;
namespace fs = std::filesystem;

namespace {

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

int main() {
  // FNV-1a 64 test vectors (Fowler, Noll, Vo), and a JSON text hashed by Python:
  //   h = 0xcbf29ce484222325; for c in text: h = ((h ^ c) * 0x100000001b3) % 2**64
  CHECK(tune::fnv1a_64("") == 0xcbf29ce484222325ULL);
  CHECK(tune::fnv1a_64("a") == 0xaf63dc4c8601ec8cULL);
  CHECK(tune::fnv1a_64("foobar") == 0x85944171f73967e8ULL);
  CHECK(tune::cache_key(nlohmann::json{{"n", 400}, {"law", "mpid"}}) == "81addf3aea6bbf63");

  // The recipe records the oracle's setting, and the key follows every data-changing field.
  tune::DefaultSurrogateOptions base;
  const nlohmann::json recipe = tune::default_surrogate_recipe(base);
  CHECK(recipe["data"]["law"] == "mpid");
  CHECK(recipe["data"]["t_final_s"] == 10.0);
  // dop853 since issue 13 (ARKODE at 1e-8 before): a model cached from the old oracle has
  // another key, and its recorded recipe differs, so it is rebuilt, not reused.
  CHECK(recipe["data"]["integrator"]["relative_tolerance"] == 1e-5);
  CHECK(recipe["data"]["integrator"]["method"] == "dop853");
  CHECK(recipe["data"]["plant"]["N"] == 2);
  CHECK(recipe["training"]["hidden"] == nlohmann::json({8, 8, 8}));
  const std::string key = tune::cache_key(recipe);
  CHECK(key.size() == 16);
  const auto key_with = [&](const std::function<void(tune::DefaultSurrogateOptions&)>& change) {
    tune::DefaultSurrogateOptions o = base;
    change(o);
    return tune::cache_key(tune::default_surrogate_recipe(o));
  };
  using O = tune::DefaultSurrogateOptions;
  CHECK(key_with([](O& o) { o.arm.link_length_m = 0.8; }) != key);
  CHECK(key_with([](O& o) { o.arm.flexural_rigidity_N_m2 = 6.4; }) != key);
  CHECK(key_with([](O& o) { o.arm.mass_per_length_kg_m = 0.3; }) != key);
  CHECK(key_with([](O& o) { o.arm.hub_inertia_kg_m2 = 2.5; }) != key);
  CHECK(key_with([](O& o) { o.arm.hub_damping_N_m_s = 3.5; }) != key);
  CHECK(key_with([](O& o) { o.arm.torque_gain_N_m_per_V = 0.04; }) != key);
  CHECK(key_with([](O& o) { o.arm.payload_inertia_kg_m2 = 1e-3; }) != key);
  CHECK(key_with([](O& o) { o.arm.modal_damping_ratio = 0.01; }) != key);
  CHECK(key_with([](O& o) { o.arm.modes = 3; }) != key);
  CHECK(key_with([](O& o) { o.domain.variables[4].upper = 5e5; }) != key);
  CHECK(key_with([](O& o) { o.domain.variables[0].lower = 6.0; }) != key);
  CHECK(key_with([](O& o) { o.patterns = 401; }) != key);
  CHECK(key_with([](O& o) { o.seed = 2; }) != key);
  // The oracle the data come from, and what the model predicts.
  CHECK(recipe["data"]["metrics"] == nlohmann::json::array());
  CHECK(recipe["data"]["u_max_V"].is_null());
  CHECK(recipe["training"]["outputs"] == nlohmann::json::array());
  CHECK(key_with([](O& o) { o.law = "pd"; }) != key);
  CHECK(key_with([](O& o) { o.t_final_s = 5; }) != key);
  CHECK(key_with([](O& o) { o.max_abs_command_V = 300; }) != key);
  CHECK(key_with([](O& o) { o.outputs = {"settling_time_s"}; }) != key);
  CHECK(key_with([](O& o) { o.outputs = {"overshoot_percent"}; }) !=
        key_with([](O& o) { o.outputs = {"settling_time_s"}; }));
  {
    O o = base;
    o.outputs = {"settling_time_s", "peak_abs_command_V"};
    o.max_abs_command_V = 300;
    o.law = "pd";
    o.t_final_s = 8;
    const nlohmann::json r = tune::default_surrogate_recipe(o);
    CHECK(r["data"]["metrics"].size() == 10);  // every metric column is recorded
    CHECK(r["data"]["u_max_V"] == 300.0);
    CHECK(r["data"]["law"] == "pd");
    CHECK(r["data"]["t_final_s"] == 8.0);
    CHECK(r["training"]["outputs"] == nlohmann::json({"settling_time_s", "peak_abs_command_V"}));
    // The fits of the outputs trained (only those) are part of the recipe.
    CHECK(r["training"]["output_fits"].size() == 2);
    CHECK(r["training"]["output_fits"].contains("settling_time_s"));
  }
  // Bad options are refused before any work, naming the field.
  CHECK_THROWS_WITH(key_with([](O& o) { o.outputs = {"settle"}; }),
                    "default surrogate: unknown output 'settle' (expected one of "
                    "integral_delta_sq, ");
  CHECK_THROWS_WITH(key_with([](O& o) { o.outputs = {"criterion"}; }),
                    "unknown output 'criterion'");
  CHECK_THROWS_WITH(key_with([](O& o) {
                      o.outputs = {"rise_time_s", "rise_time_s"};
                    }),
                    "outputs: 'rise_time_s' appears twice");
  CHECK_THROWS_WITH(key_with([](O& o) { o.max_abs_command_V = -1; }),
                    "max_abs_command_V = -1: must be > 0");
  CHECK_THROWS_WITH(key_with([](O& o) { o.law = "magic"; }), "magic");
  CHECK_THROWS_WITH(key_with([](O& o) { o.t_final_s = 0; }), "t_final_s = 0");
  // The payload is a model input, not part of the plant the data are made for.
  CHECK(key_with([](O& o) { o.arm.payload_mass_kg = 0.3; }) == key);

  // A small build in a temporary cache folder.
  const fs::path cache =
      fs::temp_directory_path() / ("flextune_cache_" + std::to_string(::getpid()));
  fs::remove_all(cache);
  std::vector<std::string> log;
  tune::DefaultSurrogateOptions o;
  o.patterns = 24;
  o.cache_dir = cache;
  o.log = [&](const std::string& m) { log.push_back(m); };
  const tune::DefaultSurrogate first = tune::default_surrogate(o);
  CHECK(!first.from_cache);
  CHECK(first.model_path.parent_path() ==
        cache / tune::cache_key(tune::default_surrogate_recipe(o)));
  const std::string built = read_text(first.model_path);

  // A model.json of another recipe (here: the right one with its law edited, as a
  // hand-placed file might be) is not used: rebuilt, and the log says why.
  {
    nlohmann::json edited = nlohmann::json::parse(built);
    edited["recipe"]["data"]["law"] = "pd";
    io::write_file_atomically(first.model_path, edited.dump());
    log.clear();
    const tune::DefaultSurrogate again = tune::default_surrogate(o);
    CHECK(!again.from_cache);
    bool said = false;
    for (const auto& m : log)
      said = said || m.find("recipe.data.law is \"pd\" there") != std::string::npos;
    CHECK(said);
    CHECK(again.model.info()["recipe"]["data"]["law"] == "mpid");
  }
  // A model without any recipe (e.g. one trained by hand and copied there) neither.
  {
    fs::copy_file(fs::path(FLEXTUNE_SOURCE_DIR) / "tests/surrogate/data/model.json",
                  first.model_path, fs::copy_options::overwrite_existing);
    log.clear();
    const tune::DefaultSurrogate again = tune::default_surrogate(o);
    CHECK(!again.from_cache);
    bool said = false;
    for (const auto& m : log) said = said || m.find("records no recipe") != std::string::npos;
    CHECK(said);
  }
  // The rebuilt model is this recipe's, and is used as it is.
  {
    const tune::DefaultSurrogate again = tune::default_surrogate(o);
    CHECK(again.from_cache);
  }
  // A damaged data set (a row edited) with the model gone: deleted and rebuilt, with a
  // message that gives no advice about --out (tune has none); the build succeeds.
  {
    const fs::path csv = first.model_path.parent_path() / "data.csv";
    fs::remove(first.model_path);
    std::string text = read_text(csv);
    const auto line2 = text.find('\n') + 1;
    text.replace(line2, text.find(',', line2) - line2, "10");  // θref of row 0, in the domain
    io::write_file_atomically(csv, text);
    log.clear();
    const tune::DefaultSurrogate again = tune::default_surrogate(o);
    CHECK(!again.from_cache);
    bool said = false;
    for (const auto& m : log) {
      said = said || m.find("cannot be resumed (line 2 is not a point of this design)") !=
                         std::string::npos;
      CHECK(m.find("--out") == std::string::npos);
    }
    CHECK(said);
    CHECK(data::load_dataset(csv).size() == 24);
  }
  // A data set whose sidecar records another recipe: the same.
  {
    const fs::path csv = first.model_path.parent_path() / "data.csv";
    fs::remove(first.model_path);
    nlohmann::json meta = io::read_json_file(data::sidecar_path(csv));
    meta["t_final_s"] = 5.0;
    io::write_json_file(data::sidecar_path(csv), meta);
    log.clear();
    const tune::DefaultSurrogate again = tune::default_surrogate(o);
    CHECK(!again.from_cache);
    bool said = false;
    for (const auto& m : log) {
      said = said || m.find("its sidecar records another recipe: t_final_s is 5.0 there") !=
                         std::string::npos;
    }
    CHECK(said);
  }
  // With outputs: the data set records the metric columns, the model predicts them, and the
  // cached model serves exactly that recipe.
  {
    tune::DefaultSurrogateOptions m = o;
    m.outputs = {"overshoot_percent", "settling_time_s"};
    const tune::DefaultSurrogate with = tune::default_surrogate(m);
    CHECK(!with.from_cache);
    CHECK(with.model_path != first.model_path);
    CHECK((with.model.output_names() ==
           std::vector<std::string>{"criterion", "overshoot_percent", "settling_time_s"}));
    const data::Dataset d = data::load_dataset(with.model_path.parent_path() / "data.csv");
    CHECK(d.metric_names.size() == 10);
    CHECK(d.metric_column("overshoot_percent") != nullptr);
    CHECK(tune::default_surrogate(m).from_cache);
    CHECK(tune::default_surrogate(o).model.output_names().size() == 1);
  }
  fs::remove_all(cache);
  return flextune_test::report();
}
