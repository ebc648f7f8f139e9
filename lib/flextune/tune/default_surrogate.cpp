#include <flextune/data/generate.hpp>
#include <flextune/io/json_file.hpp>
#include <flextune/surrogate/train.hpp>
#include <flextune/tune/default_surrogate.hpp>
#include <flextune/tune/run_farm.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <functional>

namespace flextune::tune {

std::filesystem::path default_cache_dir() {
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg != nullptr && *xdg != '\0') {
    return std::filesystem::path(xdg) / "flextune";
  }
  if (const char* home = std::getenv("HOME"); home != nullptr && *home != '\0') {
    return std::filesystem::path(home) / ".cache" / "flextune";
  }
  return ".flextune-cache";
}

// 64 bits are plenty: the hash only names a folder, and the recipe stored there is
// compared in full before use, so a collision costs a rebuild, never a wrong model.
std::string cache_key(const nlohmann::json& recipe) {
  char text[17];
  std::snprintf(text, sizeof text, "%016llx",
                static_cast<unsigned long long>(fnv1a_64(recipe.dump())));
  return text;
}

namespace {

data::GenerateOptions generate_options(const DefaultSurrogateOptions& options) {
  data::GenerateOptions gen;
  gen.n = options.patterns;
  gen.design = data::DesignKind::lhs;
  gen.seed = options.seed;
  gen.domain = options.domain;
  gen.plant = options.arm;
  gen.law = options.law;
  gen.t_final_s = options.t_final_s;
  gen.max_abs_command_V = options.max_abs_command_V;
  gen.record_metrics = !options.outputs.empty();
  return gen;
}

surrogate::TrainOptions train_options(const DefaultSurrogateOptions& options) {
  surrogate::TrainOptions train;
  train.seed = static_cast<unsigned>(options.seed);
  train.test_fraction = 0.0;
  train.outputs = options.outputs;
  return train;
}

// Refuses an output the data set will not have, before any simulator run.
void check_outputs(const std::vector<std::string>& outputs) {
  const std::vector<std::string>& recorded = data::recorded_metric_names();
  for (const std::string& name : outputs) {
    if (std::find(recorded.begin(), recorded.end(), name) == recorded.end()) {
      std::string names;
      for (const auto& r : recorded) names += (names.empty() ? "" : ", ") + r;
      throw std::invalid_argument("default surrogate: unknown output '" + name +
                                  "' (expected one of " + names + ")");
    }
  }
}

// Every TrainOptions field that changes the trained model (threads and progress do not).
nlohmann::json training_recipe(const surrogate::TrainOptions& t) {
  // The fits of the outputs trained (the others do not change the model).
  nlohmann::json fits = nlohmann::json::object();
  for (const std::string& name : t.outputs) {
    const auto it = t.output_fits.find(name);
    if (it == t.output_fits.end()) {
      fits[name] = "linear, unstable rows censored";
    } else {
      fits[name] = {{"log", it->second.log},
                    {"offset", it->second.offset},
                    {"censor_unstable", it->second.censor_unstable}};
    }
  }
  return {{"hidden", t.hidden},
          {"trainer", surrogate::trainer_name(t.trainer)},
          {"seed", t.seed},
          {"restarts", t.restarts},
          {"test_fraction", t.test_fraction},
          {"validation_fraction", t.validation_fraction},
          {"committee", t.committee},
          {"max_iterations", t.max_iterations},
          {"patience", t.patience},
          {"lm_patience", t.lm_patience},
          {"gradient_tolerance", t.gradient_tolerance},
          {"weight_decay", t.weight_decay},
          {"log_offsets", t.log_offsets},
          {"censored_unstable", t.censored_unstable},
          {"output_bound_margin", t.output_bound_margin},
          {"classifier_hidden", t.classifier_hidden},
          {"classifier_restarts", t.classifier_restarts},
          {"classifier_weight_decay", t.classifier_weight_decay},
          {"classifier_max_iterations", t.classifier_max_iterations},
          {"outputs", t.outputs},
          {"output_fits", fits}};
}

// The first place where `have` differs from `want`, as "path: have there, want wanted".
std::string first_difference(const nlohmann::json& have, const nlohmann::json& want,
                             const std::string& path) {
  if (have.is_object() && want.is_object()) {
    for (const auto& [key, value] : want.items()) {
      const std::string at = path.empty() ? key : path + "." + key;
      if (!have.contains(key)) return at + " is missing";
      const std::string d = first_difference(have[key], value, at);
      if (!d.empty()) return d;
    }
    for (const auto& [key, value] : have.items()) {
      if (!want.contains(key)) return (path.empty() ? key : path + "." + key) + " is not wanted";
    }
    return "";
  }
  if (have == want) return "";
  return path + " is " + have.dump() + " there, " + want.dump() + " wanted";
}

// Whether the data set in the cache can be resumed for this recipe: its sidecar records
// this recipe's provenance and every row is a point of this design. (generate() checks
// this too, but refuses with advice for the dataset command; the cache rebuilds instead.)
bool cached_data_usable(const data::GenerateOptions& gen, const nlohmann::json& provenance,
                        std::string* why) {
  const auto meta = data::sidecar_path(gen.out);
  if (!std::filesystem::exists(meta)) {
    *why = "it has no sidecar";
    return false;
  }
  data::Dataset old;
  try {
    old = data::load_dataset(gen.out);
  } catch (const std::exception& e) {
    *why = e.what();
    return false;
  }
  // Keys of the provenance only: the sidecar may carry more (it is the generator's file).
  for (const auto& [key, value] : provenance.items()) {
    const nlohmann::json have =
        old.provenance.is_object() && old.provenance.contains(key) ? old.provenance[key] : nullptr;
    const std::string d = first_difference(have, value, key);
    if (!d.empty()) {
      *why = "its sidecar records another recipe: " + d;
      return false;
    }
  }
  const auto points = data::design_points(gen);
  for (std::size_t r = 0; r < old.size(); ++r) {
    const std::int64_t i = r < old.index.size() ? old.index[r] : -1;
    if (i < 0 || i >= static_cast<std::int64_t>(points.size()) ||
        old.inputs[r] != points[static_cast<std::size_t>(i)]) {
      *why = "line " + std::to_string(r + 2) + " is not a point of this design";
      return false;
    }
  }
  return true;
}

}  // namespace

nlohmann::json default_surrogate_recipe(const DefaultSurrogateOptions& options) {
  const data::GenerateOptions gen = generate_options(options);
  gen.validate();
  check_outputs(options.outputs);
  const surrogate::TrainOptions train = train_options(options);
  train.validate();  // duplicates
  return {{"data", data::generation_provenance(gen)},
          {"model_format", surrogate::kModelFormatVersion},
          {"training", training_recipe(train)}};
}

DefaultSurrogate default_surrogate(const DefaultSurrogateOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const auto log = [&](const std::string& message) {
    if (options.log) options.log(message);
  };
  data::GenerateOptions gen = generate_options(options);
  const surrogate::TrainOptions train = train_options(options);
  const nlohmann::json recipe = default_surrogate_recipe(options);
  const std::filesystem::path dir =
      (options.cache_dir.empty() ? default_cache_dir() : options.cache_dir) / cache_key(recipe);
  std::filesystem::create_directories(dir);
  const std::filesystem::path model_path = dir / "model.json";

  DefaultSurrogate out;
  out.model_path = model_path;
  if (std::filesystem::exists(model_path)) {
    try {
      surrogate::Model cached = surrogate::Model::load(model_path);
      const nlohmann::json& info = cached.info();
      const std::string d = info.contains("recipe")
                                ? first_difference(info["recipe"], recipe, "recipe")
                                : "it records no recipe";
      if (d.empty()) {
        out.model = std::move(cached);
        out.from_cache = true;
      } else {
        log("cached model " + model_path.string() + " is not this recipe's (" + d +
            "): rebuilding");
      }
    } catch (const std::exception& e) {
      log(std::string("cached model unusable, rebuilding: ") + e.what());
    }
  }
  if (!out.from_cache) {
    log("building the default surrogate (" + std::to_string(gen.n) +
        " simulator runs + training) in " + dir.string());
    gen.out = dir / "data.csv";  // checkpointed: an interrupted build resumes
    gen.out_lock = data::GenerateOptions::OutLock::wait;  // a concurrent build: use its rows
    std::string why;
    if (std::filesystem::exists(gen.out) && !cached_data_usable(gen, recipe["data"], &why)) {
      log("cached data set " + gen.out.string() + " cannot be resumed (" + why +
          "): deleting it and rebuilding");
      std::filesystem::remove(gen.out);
      std::filesystem::remove(data::sidecar_path(gen.out));
    }
    if (RunFarm* farm = run_farm()) {
      // Under mpirun: the runs on every rank, as many chunks at once as the farm takes.
      gen.evaluator = farm_evaluator(*farm);
      gen.threads = static_cast<unsigned>(std::max<std::size_t>(1, farm->capacity()));
    }
    const data::Dataset dataset = data::generate(gen);
    surrogate::TrainSummary report = [&] {
      try {
        return surrogate::train(dataset, train);
      } catch (const std::invalid_argument& e) {
        // Said in the user's terms: the data are the cache's, the cause is the domain.
        throw std::invalid_argument(
            std::string("the default surrogate cannot be fitted on its ") +
            std::to_string(dataset.size()) + " simulator runs (" + e.what() +
            "): the bounds reach far into the unstable region; narrow them, use the oracle "
            "strategy, or a model of your own");
      }
    }();
    report.model.info()["recipe"] = recipe;
    report.model.save(model_path);
    io::write_json_file(dir / "recipe.json", recipe);
    out.model = std::move(report.model);
  }
  out.build_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace flextune::tune
