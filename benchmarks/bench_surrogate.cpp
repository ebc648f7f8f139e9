// Surrogate costs: one evaluation of the network (goal ≤ 200 ns for the
// chapter's 5-5-7-1), with gradient, feasibility, batched; and end to end, generating
// 220 LHS patterns with the oracle (goal < 2 s on 2 cores) and training on them (goal
// < 1 s for 5-5-7-1).
#include <flextune/data/generate.hpp>
#include <flextune/surrogate/adaptive_design.hpp>
#include <flextune/surrogate/train.hpp>

#include <benchmark/benchmark.h>

#include <algorithm>
#include <thread>

using namespace flextune;

namespace {

// A model of the given architecture with random weights: the cost of an evaluation does
// not depend on the values.
surrogate::Model random_model(const std::vector<int>& hidden, int committee) {
  std::vector<surrogate::InputScaling> in;
  for (const auto& v : data::Domain::arm_default().variables) {
    const bool log = v.name == "kvc" || v.name == "theta_ref_deg";
    in.push_back({v.name, v.lower, v.upper, log, v.name == "kvc" ? 2e4 : 0.0});
  }
  std::vector<int> sizes{5};
  sizes.insert(sizes.end(), hidden.begin(), hidden.end());
  sizes.push_back(1);
  std::vector<surrogate::Mlp> nets;
  for (int m = 0; m < committee; ++m) {
    surrogate::Mlp net(sizes);
    net.initialise(static_cast<unsigned long long>(m + 1));
    nets.push_back(net);
  }
  surrogate::Mlp cls({5, 8, 1});
  cls.initialise(99);
  return surrogate::Model(in, surrogate::TargetScaling{-8, 2, -14, 4}, nets, cls, 1.0,
                          nlohmann::json::object());
}

std::vector<std::array<double, 5>> points(std::size_t n) {
  std::vector<std::array<double, 5>> p;
  const auto d = data::Domain::arm_default();
  for (const auto& u : data::unit_design(data::DesignKind::random, n, 5, 7)) {
    const std::vector<double> v = d.from_unit(u);
    std::array<double, 5> x{};
    std::copy(v.begin(), v.end(), x.begin());
    p.push_back(x);
  }
  return p;
}

const std::vector<int>& architecture(int which) {
  static const std::vector<std::vector<int>> a = {{5, 7}, {10, 10, 10}, {8, 8, 8}};
  return a[static_cast<std::size_t>(which)];
}

void BM_Predict(benchmark::State& state) {
  const auto model = random_model(architecture(static_cast<int>(state.range(0))),
                                  static_cast<int>(state.range(1)));
  const auto p = points(1024);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(model.predict(p[i].data()));
    i = (i + 1) & 1023;
  }
}
// {architecture, committee}: the chapter's 5-7 alone, committees of 5, and the default
// (8-8-8, committee of 10).
BENCHMARK(BM_Predict)
    ->Args({0, 1})
    ->Args({1, 1})
    ->Args({1, 5})
    ->Args({2, 5})
    ->Args({0, 5})
    ->Args({2, 10});

void BM_PredictWithGradient(benchmark::State& state) {
  const auto model = random_model(architecture(static_cast<int>(state.range(0))),
                                  static_cast<int>(state.range(1)));
  const auto p = points(1024);
  std::size_t i = 0;
  double g[5];
  for (auto _ : state) {
    benchmark::DoNotOptimize(model.predict_with_gradient(p[i].data(), g));
    benchmark::ClobberMemory();
    i = (i + 1) & 1023;
  }
}
BENCHMARK(BM_PredictWithGradient)->Args({0, 1})->Args({2, 10});

void BM_StableProbability(benchmark::State& state) {
  const auto model = random_model({5, 7}, 1);
  const auto p = points(1024);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(model.stable_probability(p[i].data()));
    i = (i + 1) & 1023;
  }
}
BENCHMARK(BM_StableProbability);

// 1024 points per iteration; items/s is predictions per second.
void BM_PredictBatch(benchmark::State& state) {
  const auto model = random_model(architecture(static_cast<int>(state.range(0))),
                                  static_cast<int>(state.range(1)));
  const auto p = points(1024);
  std::vector<double> out(p.size());
  for (auto _ : state) {
    for (std::size_t i = 0; i < p.size(); ++i) out[i] = model.predict(p[i].data());
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(p.size()));
}
BENCHMARK(BM_PredictBatch)->Args({0, 1})->Args({2, 10});

const data::Dataset& dataset_220() {
  static const data::Dataset d = [] {
    data::GenerateOptions o;
    o.n = 220;
    o.seed = 1;
    return data::generate(o);
  }();
  return d;
}

// Oracle patterns: 220 LHS points on all cores (the goal is for 2 cores).
void BM_Generate220(benchmark::State& state) {
  data::GenerateOptions o;
  o.n = 220;
  o.seed = 1;
  o.threads = static_cast<unsigned>(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(data::generate(o).size());
}
BENCHMARK(BM_Generate220)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(2)
    ->UseRealTime();

// The adaptive design of 220 (120 LHS, two stages of 50 chosen by screening models) on
// 2 threads: the oracle runs plus two screening fits and the candidate scoring.
void BM_GenerateAdaptive220(benchmark::State& state) {
  data::GenerateOptions o;
  o.n = 220;
  o.seed = 1;
  o.threads = 2;
  for (auto _ : state) {
    benchmark::DoNotOptimize(surrogate::generate_adaptive(o, {}).size());
  }
}
BENCHMARK(BM_GenerateAdaptive220)->Unit(benchmark::kMillisecond)->Iterations(2)->UseRealTime();

// Training on 220 patterns: {architecture, committee, restarts}.
void BM_Train220(benchmark::State& state) {
  const data::Dataset& d = dataset_220();
  surrogate::TrainOptions o;
  o.hidden = architecture(static_cast<int>(state.range(0)));
  o.committee = static_cast<int>(state.range(1));
  o.restarts = static_cast<int>(state.range(2));
  o.test_fraction = 0;
  o.threads = 2;
  for (auto _ : state) benchmark::DoNotOptimize(surrogate::train(d, o).wall_time_s);
}
BENCHMARK(BM_Train220)
    ->Args({0, 1, 1})
    ->Args({0, 1, 8})
    ->Args({2, 5, 4})
    ->Args({2, 10, 2})
    ->Args({1, 5, 4})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(2)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
