#include <flextune/data/generate.hpp>
#include <flextune/io/json_file.hpp>
#include <flextune/surrogate/train.hpp>
#include <flextune/tune/default_surrogate.hpp>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <sstream>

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

DefaultSurrogate default_surrogate(const DefaultSurrogateOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  data::GenerateOptions gen;
  gen.n = options.patterns;
  gen.design = data::DesignKind::lhs;
  gen.seed = options.seed;
  gen.domain = options.domain;
  gen.plant = options.arm;
  surrogate::TrainOptions train;
  train.seed = static_cast<unsigned>(options.seed);
  train.test_fraction = 0.0;

  // The cache key is the whole recipe: data provenance (plant, domain, design, seed, n)
  // and the model format; a change in any of them builds a new model.
  nlohmann::json recipe;
  recipe["data"] = data::generation_provenance(gen);
  recipe["model_format"] = surrogate::kModelFormatVersion;
  recipe["hidden"] = train.hidden;
  recipe["trainer"] = train.trainer;
  recipe["restarts"] = train.restarts;
  recipe["committee"] = train.committee;
  recipe["patience"] = train.patience;
  recipe["max_iterations"] = train.max_iterations;
  recipe["classifier_hidden"] = train.classifier_hidden;
  recipe["classifier_weight_decay"] = train.classifier_weight_decay;
  recipe["log_offsets"] = train.log_offsets;
  recipe["censored_unstable"] = train.censored_unstable;
  std::ostringstream key;
  key << std::hex << std::hash<std::string>{}(recipe.dump());
  const std::filesystem::path dir =
      (options.cache_dir.empty() ? default_cache_dir() : options.cache_dir) / key.str();
  std::filesystem::create_directories(dir);
  const std::filesystem::path model_path = dir / "model.json";

  DefaultSurrogate out;
  out.model_path = model_path;
  if (std::filesystem::exists(model_path)) {
    try {
      out.model = surrogate::Model::load(model_path);
      out.from_cache = true;
    } catch (const std::exception& e) {
      if (options.log) options.log(std::string("cached model unusable, rebuilding: ") + e.what());
    }
  }
  if (!out.from_cache) {
    if (options.log) {
      options.log("building the default surrogate (" + std::to_string(gen.n) +
                  " simulator runs + training) in " + dir.string());
    }
    gen.out = dir / "data.csv";  // checkpointed: an interrupted build resumes
    gen.out_lock = data::GenerateOptions::OutLock::wait;  // a concurrent build: use its rows
    const data::Dataset dataset = data::generate(gen);
    surrogate::TrainReport report = surrogate::train(dataset, train);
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
