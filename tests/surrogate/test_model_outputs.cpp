// A model with several outputs: each metric output has its own committee and transform,
// predicts fresh points of a known function, rises where its value is +inf (censored, as
// unsettled runs are), has exact gradients, survives save and load bit for bit, and is
// refused when asked for what it cannot be; a model of 12 inputs predicts what its
// networks give by hand (no fixed-size input buffer anywhere in the prediction path).
#include <flextune/io/atomic_file.hpp>
#include <flextune/surrogate/train.hpp>

#include "check.hpp"
#include "smooth_data.hpp"

#include <unistd.h>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <limits>

using namespace flextune;
using namespace flextune::surrogate;
namespace fs = std::filesystem;

namespace {

TrainOptions options() {
  TrainOptions o;
  o.hidden = {8};
  o.seed = 3;
  o.restarts = 2;
  o.committee = 3;
  o.test_fraction = 0.0;
  o.max_iterations = 2000;
  o.patience = 300;
  o.log_offsets.clear();
  o.classifier_hidden = {6};
  o.classifier_weight_decay = 0.1;
  o.threads = 2;
  o.outputs = {"settling_time_s", "overshoot_percent"};
  o.output_fits = {{"settling_time_s", {true, 0.0, true}},
                   {"overshoot_percent", {true, 0.1, true}}};
  return o;
}

double relative_error(double a, double b) {
  return std::fabs(a - b) / std::max(1e-8, std::max(std::fabs(a), std::fabs(b)));
}

}  // namespace

int main() {
  data::Dataset train_set = flextune_test::smooth_dataset(300, data::DesignKind::lhs, 2, true);
  flextune_test::add_smooth_metrics(train_set);
  data::Dataset fresh = flextune_test::smooth_dataset(400, data::DesignKind::random, 97, true);
  flextune_test::add_smooth_metrics(fresh);

  const TrainSummary t = train(train_set, options());
  const Model& model = t.model;
  CHECK((model.output_names() ==
         std::vector<std::string>{"criterion", "settling_time_s", "overshoot_percent"}));
  CHECK(model.find_output("criterion") == std::optional<std::size_t>(0));
  CHECK(model.find_output("overshoot_percent") == std::optional<std::size_t>(2));
  CHECK(!model.find_output("rise_time_s"));
  CHECK(model.outputs()[1].committee.size() == 3);
  CHECK(model.outputs()[2].scaling.text() == "log(y + 0.1)");
  CHECK(t.outputs.size() == 3 && t.outputs[1].name == "settling_time_s");
  CHECK(t.outputs[1].censored > 0);  // the unsettled and unstable rows

  // Fresh points of the known functions, on the stable rows with a finite value. Measured:
  // NMSE 5.2e-4 (settling), 1.2e-3 (overshoot); the bounds leave a factor 4 or more.
  const FitMetrics settling = evaluate_fit(model, fresh, {}, 1);
  const FitMetrics overshoot = evaluate_fit(model, fresh, {}, 2);
  std::printf(
      "fresh: settling_time_s %zu points NMSE %.3g r %.5f; overshoot_percent %zu points "
      "NMSE %.3g r %.5f\n",
      settling.count, settling.nmse, settling.r, overshoot.count, overshoot.nmse, overshoot.r);
  CHECK(settling.count > 200 && overshoot.count > 200);
  CHECK(settling.nmse <= 5e-3 && settling.r >= 0.997);
  CHECK(overshoot.nmse <= 5e-3 && overshoot.r >= 0.997);
  // Where the settling time is +inf (not settled), the prediction is at least near the
  // largest finite value of the training data: the one-sided targets hold it up.
  {
    double largest = 0, shortfall = 0;
    int unsettled = 0;
    for (std::size_t r = 0; r < train_set.size(); ++r) {
      const double y = train_set.metric_values[0][r];
      if (train_set.stable[r] && std::isfinite(y)) largest = std::max(largest, y);
    }
    for (std::size_t r = 0; r < fresh.size(); ++r) {
      if (!fresh.stable[r] || std::isfinite(fresh.metric_values[0][r])) continue;
      ++unsettled;
      shortfall += std::max(0.0, largest - model.predict_output(1, fresh.inputs[r].data()));
    }
    std::printf(
        "%d unsettled fresh points: mean shortfall below the largest settling time "
        "%.3f s: %.3f s\n",
        unsettled, largest, shortfall / unsettled);
    CHECK(unsettled >= 10);
    CHECK(shortfall / unsettled <= 0.25);  // measured 0.089; 0.55 with the +inf rows left out
  }
  // Output 0 is the criterion of the single-output API.
  for (const auto& x : fresh.inputs) {
    CHECK(model.predict_output(0, x.data()) == model.predict(x.data()));
  }
  CHECK_THROWS_WITH(model.predict_output(3, fresh.inputs[0].data()), "output 3 does not exist");
  CHECK_THROWS_WITH(model.predict_output(1, std::vector<double>{0.5, 2.5}.data()),
                    "b = 2.5 is outside the model's domain [0, 2]");

  // Gradients in physical units against central differences, for every output (log with
  // and without offset), away from the output bounds.
  for (std::size_t k = 0; k < 3; ++k) {
    double worst = 0;
    for (const auto& x : {std::vector<double>{-0.3, 0.7}, std::vector<double>{0.4, 1.1}}) {
      double g[2];
      const double y = model.predict_output(k, x.data(), g);
      CHECK(y == model.predict_output(k, x.data()));
      for (int i = 0; i < 2; ++i) {
        std::vector<double> xp = x, xm = x;
        xp[i] += 1e-6;
        xm[i] -= 1e-6;
        const double fd =
            (model.predict_output(k, xp.data()) - model.predict_output(k, xm.data())) / 2e-6;
        worst = std::max(worst, relative_error(g[i], fd));
      }
    }
    CHECK(worst <= 1e-6);
  }

  // Save and load: the same file, the same predictions bit for bit.
  {
    const fs::path dir =
        fs::temp_directory_path() / ("flextune_outputs_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    model.save(dir / "m.json");
    const Model back = Model::load(dir / "m.json");
    CHECK(back.to_json() == model.to_json());
    CHECK(back.output_names() == model.output_names());
    for (const auto& x : fresh.inputs) {
      for (std::size_t k = 0; k < 3; ++k) {
        double g1[2], g2[2];
        CHECK(back.predict_output(k, x.data(), g1) == model.predict_output(k, x.data(), g2));
        CHECK(g1[0] == g2[0] && g1[1] == g2[1]);
      }
    }
    // Broken outputs, each named.
    const auto refused = [&](const std::function<void(nlohmann::json&)>& edit,
                             const std::string& text) {
      nlohmann::json j = model.to_json();
      edit(j);
      io::write_file_atomically(dir / "bad.json", j.dump());
      CHECK_THROWS_WITH(Model::load(dir / "bad.json"), text);
    };
    refused([](nlohmann::json& j) { j["outputs"][1]["transform"] = "sqrt"; },
            "output 1 ('settling_time_s'): transform 'sqrt' (expected log or linear)");
    refused([](nlohmann::json& j) { j["outputs"][2]["std"] = 0; },
            "output 'overshoot_percent': invalid scaling");
    refused([](nlohmann::json& j) { j["outputs"][2]["name"] = "settling_time_s"; },
            "output 'settling_time_s' appears twice");
    refused([](nlohmann::json& j) { j["outputs"].erase(0); },
            "output 0 must be the criterion as log(y), got 'settling_time_s'");
    refused([](nlohmann::json& j) { j["outputs"][1]["regressors"] = nlohmann::json::array(); },
            "output 1 ('settling_time_s'): 'regressors' must be a non-empty array");
    refused([](nlohmann::json& j) { j["outputs"][2].erase("offset"); },
            "output 2 ('overshoot_percent'): missing key 'offset'");
    fs::remove_all(dir);
  }

  // Training refuses what it cannot fit, naming it.
  {
    TrainOptions o = options();
    o.outputs = {"settling_time_s", "rise_time_s"};
    CHECK_THROWS_WITH(train(train_set, o),
                      "smooth: output 'rise_time_s' is not a metric column (its metric columns: "
                      "settling_time_s, overshoot_percent)");
    CHECK_THROWS_WITH(
        check_outputs(flextune_test::smooth_dataset(20, data::DesignKind::lhs, 1, false),
                      {"settling_time_s"}),
        "output 'settling_time_s' is not a metric column (it has no metric "
        "columns: flextune dataset --metrics records them)");
    o.outputs = {"criterion"};
    CHECK_THROWS_WITH(train(train_set, o), "outputs = 'criterion': the criterion is output 0");
    o.outputs = {"overshoot_percent", "overshoot_percent"};
    CHECK_THROWS_WITH(train(train_set, o), "outputs: 'overshoot_percent' appears twice");
    o.outputs = {"overshoot_percent"};
    o.output_fits["overshoot_percent"] = {true, 0.0, true};  // log(0) on a third of the rows
    CHECK_THROWS_WITH(train(train_set, o), "output 'overshoot_percent' at row");
    CHECK_THROWS_WITH(train(train_set, o), "log(y) is undefined for y = 0");
    o.output_fits["overshoot_percent"] = {true, std::numeric_limits<double>::infinity(), true};
    CHECK_THROWS_WITH(train(train_set, o), "output_fits[overshoot_percent].offset = inf");
  }

  // Twelve inputs, assembled by hand: every prediction is the networks' value at the scaled
  // inputs, and the gradient reaches the last input too.
  {
    const int n = 12;
    std::vector<InputScaling> in;
    for (int i = 0; i < n; ++i) {
      std::string name = "x";  // appended: g++ 12 warns falsely (-Wrestrict) on "x" + ...
      name += std::to_string(i);
      in.push_back({name, -1.0 - i, 2.0 + i, i % 3 == 0, i % 3 == 0 ? 20.0 : 0.0});
    }
    Mlp c1({n, 6, 1}), c2({n, 6, 1}), m1({n, 5, 1}), cls({n, 3, 1});
    c1.initialise(1);
    c2.initialise(2);
    m1.initialise(3);
    cls.initialise(4);
    const auto output = [](const std::string& name, bool log, double mean, double std,
                           std::vector<Mlp> committee) {
      Output o;
      o.scaling.name = name;
      o.scaling.log = log;
      o.scaling.mean = mean;
      o.scaling.std = std;
      o.committee = std::move(committee);
      return o;
    };
    const std::vector<Output> outputs = {output("criterion", true, -6.0, 1.5, {c1, c2}),
                                         output("peak_abs_command_V", false, 200.0, 40.0, {m1})};
    const Model big(in, outputs, cls, 1.0, nlohmann::json::object());
    std::vector<double> x(n), u(n);
    for (int i = 0; i < n; ++i) x[i] = 0.3 * i - 0.5;
    for (int i = 0; i < n; ++i) {
      const double lo = -1.0 - i, hi = 2.0 + i;
      const auto T = [&](double v) { return i % 3 == 0 ? std::log(v + 20.0) : v; };
      u[i] = -1.0 + 2.0 * (T(x[i]) - T(lo)) / (T(hi) - T(lo));
    }
    const double criterion = std::exp(
        -6.0 + 1.5 * 0.5 * (c1.evaluate(u.data(), nullptr) + c2.evaluate(u.data(), nullptr)));
    const double peak = 200.0 + 40.0 * m1.evaluate(u.data(), nullptr);
    CHECK_NEAR(big.predict(x.data()), criterion, 1e-13, 0.0);
    CHECK_NEAR(big.predict_output(1, x.data()), peak, 1e-13, 0.0);
    CHECK_NEAR(big.stable_probability(x.data()),
               1.0 / (1.0 + std::exp(-cls.evaluate(u.data(), nullptr))), 1e-13, 0.0);
    std::vector<double> g(n);
    (void)big.predict_output(1, x.data(), g.data());
    for (int i = 0; i < n; ++i) {
      std::vector<double> xp = x, xm = x;
      xp[i] += 1e-6;
      xm[i] -= 1e-6;
      const double fd =
          (big.predict_output(1, xp.data()) - big.predict_output(1, xm.data())) / 2e-6;
      CHECK(relative_error(g[i], fd) <= 1e-6);
    }
    // Assembly refuses a model whose first output is not the criterion, or a name twice.
    std::vector<Output> swapped = {outputs[1], outputs[0]};
    CHECK_THROWS_WITH(
        Model(in, swapped, cls, 1.0, nlohmann::json::object()),
        "output 0 must be the criterion as log(y), got 'peak_abs_command_V' as linear");
    std::vector<Output> twice = {outputs[0], outputs[1], outputs[1]};
    CHECK_THROWS_WITH(Model(in, twice, cls, 1.0, nlohmann::json::object()),
                      "output 'peak_abs_command_V' appears twice");
  }
  return flextune_test::report();
}
