// Model files: save → load reproduces every prediction bit for bit; loading refuses a
// file of another format version, with inconsistent layer sizes, or with missing parts,
// and says which; a version-1 file (tests/surrogate/data/model.json) still loads and
// predicts what flextune predicted with it before version 2.
#include <flextune/io/atomic_file.hpp>
#include <flextune/surrogate/train.hpp>

#include "check.hpp"
#include "smooth_data.hpp"

#include <unistd.h>
#include <filesystem>

using namespace flextune;
using namespace flextune::surrogate;
namespace fs = std::filesystem;

int main() {
  const fs::path dir = fs::temp_directory_path() / ("flextune_model_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const data::Dataset d = flextune_test::smooth_dataset(120, data::DesignKind::lhs, 4, true);
  TrainOptions o;
  o.hidden = {6, 4};
  o.restarts = 2;
  o.committee = 2;
  o.max_iterations = 300;
  o.log_offsets = {{"b", 0.5}};
  o.test_fraction = 0.1;
  o.threads = 2;
  const Model model = train(d, o).model;
  CHECK(!model.classifier().sizes().empty());
  CHECK(model.regressors().size() == 2);
  CHECK((model.input_names() == std::vector<std::string>{"a", "b"}));

  const fs::path path = dir / "model.json";
  model.save(path);
  const Model back = Model::load(path);
  CHECK(back.to_json() == model.to_json());
  const auto points = data::unit_design(data::DesignKind::random, 200, 2, 5);
  for (const auto& u : points) {
    const double x[2] = {-1.0 + 2.0 * u[0], 2.0 * u[1]};
    double g1[2], g2[2];
    CHECK(model.predict(x) == back.predict(x));
    CHECK(model.predict_with_gradient(x, g1) == back.predict_with_gradient(x, g2));
    CHECK(g1[0] == g2[0] && g1[1] == g2[1]);
    CHECK(model.stable_probability(x) == back.stable_probability(x));
  }
  std::string why;
  const double outside[2] = {0.0, 2.5};
  CHECK(!back.in_domain(outside, &why));
  CHECK(why == "b = 2.5 is outside the model's domain [0, 2]");

  // Broken files, each refused with the reason.
  const nlohmann::json good = model.to_json();
  const auto refuse = [&](nlohmann::json j, const std::string& text) {
    const fs::path p = dir / "bad.json";
    io::write_file_atomically(p, j.dump());
    CHECK_THROWS_WITH(Model::load(p), text);
  };
  CHECK(good["format_version"] == 2);
  {
    auto j = good;
    j["format_version"] = 3;
    refuse(j, "format_version 3 is not supported (this flextune reads versions 1 and 2)");
  }
  {
    auto j = good;
    j["outputs"][0]["regressors"][0]["layers"] = {2, 5, 4, 1};
    refuse(j, "output 0 ('criterion'): regressor 0: 'weights' must hold");
  }
  {
    auto j = good;
    j["outputs"][0]["regressors"][1]["layers"] = {3, 6, 4, 1};
    refuse(j, "must start with the 2 inputs");
  }
  {
    auto j = good;
    j.erase("outputs");
    refuse(j, "missing 'outputs'");
  }
  {
    auto j = good;
    j["classifier"]["weights"].erase(0);
    refuse(j, "classifier: 'weights' must hold");
  }
  {
    auto j = good;
    j["outputs"][0]["regressors"][0]["weights"][3] = "x";
    refuse(j, "weight 3 is not a finite number");
  }
  {
    auto j = good;
    j.erase("metrics");
    refuse(j, "missing 'metrics'");
  }
  {
    auto j = good;
    j["inputs"][0]["upper"] = -2;
    refuse(j, "input 'a' has range [-1, -2]");
  }
  {
    auto j = good;
    j["format"] = "something-else";
    refuse(j, "not a flextune surrogate model");
  }
  {
    const fs::path p = dir / "garbage.json";
    io::write_file_atomically(p, "{not json");
    CHECK_THROWS_WITH(Model::load(p), "malformed JSON");
  }
  CHECK_THROWS(Model::load(dir / "missing.json"), std::invalid_argument);

  // Version 1 (the criterion alone, as "target" and "regressors"): loads as one output,
  // with the predictions `flextune predict` printed for tests/surrogate/data/cases.csv
  // before version 2 existed.
  {
    const Model v1 =
        Model::load(std::string(FLEXTUNE_SOURCE_DIR) + "/tests/surrogate/data/model.json");
    CHECK(v1.output_names() == std::vector<std::string>{"criterion"});
    CHECK(v1.outputs()[0].scaling.text() == "log(y)");
    const double cases[3][5] = {
        {24, 0.5, 600, 400, 0}, {24, 0.5, 600, 400, 800000}, {10, 0.3, 500, 200, 300000}};
    const double criterion[3] = {0.0016653527616595156, 0.0004708651520788849,
                                 1.4777053828523232e-05};
    const double probability[3] = {0.9999999903511027, 0.9999999365478458, 0.9999999754712584};
    for (int i = 0; i < 3; ++i) {
      CHECK_NEAR(v1.predict(cases[i]), criterion[i], 1e-15, 0.0);
      CHECK_NEAR(v1.predict_output(0, cases[i]), criterion[i], 1e-15, 0.0);
      CHECK_NEAR(v1.stable_probability(cases[i]), probability[i], 1e-15, 0.0);
    }
    // Written again, it is a version-2 file with the same predictions.
    const Model again = Model::from_json(v1.to_json(), "again.json");
    CHECK(again.to_json()["format_version"] == 2);
    for (int i = 0; i < 3; ++i) CHECK(again.predict(cases[i]) == v1.predict(cases[i]));
  }
  const double x[2] = {0.0, 1.0};
  CHECK_THROWS_WITH(Model().predict(x), "empty");
  fs::remove_all(dir);
  return flextune_test::report();
}
