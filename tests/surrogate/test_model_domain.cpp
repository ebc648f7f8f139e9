// One domain rule: a model asked outside the domain it was trained on refuses, naming the
// variable, its value and the range, in every prediction call; inside (bounds included) it
// gives the same value as the network evaluated by hand.
#include <flextune/surrogate/model.hpp>

#include "check.hpp"

#include <cmath>
#include <limits>

using namespace flextune::surrogate;

int main() {
  // Linear scalings, no output bound: C = exp(mean + std · net(u)), u = 2 (x − lo)/(hi − lo) − 1.
  const std::vector<InputScaling> in = {{"theta_ref_deg", 5, 25, false, 0.0},
                                        {"kvc", 0, 1e6, false, 0.0}};
  Mlp net({2, 4, 1});
  net.initialise(7);
  Mlp cls({2, 3, 1});
  cls.initialise(8);
  const Model model(in, TargetScaling{-8.0, 2.0, -1e300, 1e300}, {net}, cls, 1.0,
                    nlohmann::json::object());
  const auto by_hand = [&](const double* x) {
    const double u[2] = {2 * (x[0] - 5) / 20 - 1, 2 * x[1] / 1e6 - 1};
    return std::exp(-8.0 + 2.0 * net.evaluate(u, nullptr));
  };
  const auto probability_by_hand = [&](const double* x) {
    const double u[2] = {2 * (x[0] - 5) / 20 - 1, 2 * x[1] / 1e6 - 1};
    return 1.0 / (1.0 + std::exp(-cls.evaluate(u, nullptr)));
  };

  // Inside, and on the bounds themselves: the network's value.
  for (const auto& p : {std::array<double, 2>{17.0, 3.5e5}, std::array<double, 2>{5.0, 0.0},
                        std::array<double, 2>{25.0, 1e6}}) {
    CHECK_NEAR(model.predict(p.data()), by_hand(p.data()), 1e-12, 0.0);
    double g[2];
    CHECK_NEAR(model.predict_with_gradient(p.data(), g), by_hand(p.data()), 1e-12, 0.0);
    CHECK_NEAR(std::exp(model.predict_log(p.data())), by_hand(p.data()), 1e-12, 0.0);
    CHECK_NEAR(model.stable_probability(p.data()), probability_by_hand(p.data()), 1e-12, 0.0);
  }

  // Outside: every call refuses with in_domain's message.
  const double beyond[2] = {17.0, 2e6};
  const std::string message = "kvc = 2000000 is outside the model's domain [0, 1000000]";
  double g[2];
  CHECK_THROWS_WITH(model.predict(beyond), message);
  CHECK_THROWS_WITH(model.predict_log(beyond), message);
  CHECK_THROWS_WITH(model.predict_with_gradient(beyond, g), message);
  CHECK_THROWS_WITH(model.stable_probability(beyond), message);
  CHECK_THROWS(model.predict(beyond), std::invalid_argument);
  const double below[2] = {4.5, 1e5};
  CHECK_THROWS_WITH(model.predict(below), "theta_ref_deg = 4.5 is outside the model's domain");
  // One ulp beyond the bound is outside: the check is exact (callers keep to the bounds),
  // and the message shows the value with the digits that make it differ from the bound.
  const double ulp_beyond[2] = {std::nextafter(25.0, 30.0), 1e5};
  CHECK_THROWS_WITH(model.predict(ulp_beyond),
                    "theta_ref_deg = 25.000000000000004 is outside the model's domain [5, 25]");
  const double not_a_number[2] = {17.0, std::numeric_limits<double>::quiet_NaN()};
  CHECK_THROWS_WITH(model.stable_probability(not_a_number), "kvc = nan is outside");

  return flextune_test::report();
}
