#include <flextune/tune/archived_objective.hpp>
#include <flextune/tune/run_farm.hpp>

#include <algorithm>
#include <optional>
#include <stdexcept>
#include <unordered_map>

namespace flextune::tune {

ArchivedObjective::ArchivedObjective(const OracleObjective& oracle, archive::Archive& archive)
    : Objective(oracle.gain_names(), oracle.requirement_names()),
      oracle_(oracle),
      archive_(archive) {}

sim::SimulationResult ArchivedObjective::run_or_read(const double* gains, bool all_metrics) const {
  count();
  const std::string key = oracle_.run_key(gains, all_metrics).bytes();
  if (auto held = archive_.find(key)) {
    ++hits_;
    return std::move(*held);
  }
  ++runs_;
  sim::SimulationResult r = all_metrics ? oracle_.simulate_all_metrics(gains) : oracle_.run(gains);
  archive_.add_all({{key, r}});
  return r;
}

Evaluation evaluate_through(const OracleObjective& oracle, archive::Archive& archive,
                            const double* gains, bool* hit) {
  const std::string key = oracle.run_key(gains).bytes();
  if (auto held = archive.find(key)) {
    *hit = true;
    return oracle.evaluation_of(*held);
  }
  *hit = false;
  const sim::SimulationResult r = oracle.run(gains);
  archive.add_all({{key, r}});
  return oracle.evaluation_of(r);
}

Evaluation ArchivedObjective::evaluate(const double* gains) const {
  return oracle_.evaluation_of(run_or_read(gains, false));
}

sim::SimulationResult ArchivedObjective::simulate_all_metrics(const double* gains) const {
  return run_or_read(gains, true);
}

std::vector<Evaluation> ArchivedObjective::evaluate_all(
    const std::vector<std::vector<double>>& points) const {
  std::vector<std::string> keys;
  keys.reserve(points.size());
  std::vector<std::optional<sim::SimulationResult>> results(points.size());
  std::vector<std::vector<double>> missing;
  std::vector<std::string> missing_keys;  // in the order of `missing`: the file's order
  std::unordered_map<std::string, std::size_t> missing_index;  // key -> into `missing`
  std::vector<std::size_t> from_run(points.size(), 0);
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (points[i].size() != dimension()) {
      throw std::invalid_argument("evaluate_all: a point has " + std::to_string(points[i].size()) +
                                  " gains, the objective takes " + std::to_string(dimension()));
    }
    count();
    keys.push_back(oracle_.run_key(points[i].data()).bytes());
    if ((results[i] = archive_.find(keys.back()))) {
      ++hits_;
      continue;
    }
    auto [it, added] = missing_index.try_emplace(keys.back(), missing.size());
    if (added) {
      missing.push_back(points[i]);
      missing_keys.push_back(keys.back());
    } else {
      ++hits_;  // the same point earlier in this batch: run once, not twice
    }
    from_run[i] = it->second;
  }
  // The runs go in pieces, each stored as soon as it is back, so that an interrupted
  // batch (a killed sweep of thousands of runs) keeps all but its last piece. A piece keeps
  // every core or farm rank busy many times over (64 runs each), and at least 256 runs
  // (~8 ms of the batch oracle on two cores) makes the archive's cost per piece negligible.
  const std::size_t piece = std::max<std::size_t>(256, 64 * std::size_t{oracle_threads()});
  std::vector<sim::SimulationResult> runs;
  runs.reserve(missing.size());
  for (std::size_t begin = 0; begin < missing.size(); begin += piece) {
    const std::size_t end = std::min(missing.size(), begin + piece);
    std::vector<sim::SimulationResult> got = oracle_.run_all(std::vector<std::vector<double>>(
        missing.begin() + static_cast<long>(begin), missing.begin() + static_cast<long>(end)));
    runs_ += static_cast<long>(got.size());
    std::vector<std::pair<std::string, sim::SimulationResult>> store;
    store.reserve(got.size());
    for (std::size_t j = 0; j < got.size(); ++j)
      store.emplace_back(missing_keys[begin + j], got[j]);
    archive_.add_all(store);
    for (auto& r : got) runs.push_back(std::move(r));
  }
  std::vector<Evaluation> out;
  out.reserve(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    out.push_back(oracle_.evaluation_of(results[i] ? *results[i] : runs[from_run[i]]));
  }
  return out;
}

}  // namespace flextune::tune
