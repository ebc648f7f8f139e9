#include <flextune/data/generate.hpp>
#include <flextune/sim/batch_oracle.hpp>
#include <flextune/tune/run_farm.hpp>

#include <algorithm>
#include <array>
#include <atomic>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <thread>

namespace flextune::tune {

namespace {

std::atomic<RunFarm*> installed{nullptr};

std::array<double, 9> arm_values(const plant::ArmParams& p) {
  return {p.link_length_m,     p.flexural_rigidity_N_m2, p.mass_per_length_kg_m,
          p.hub_inertia_kg_m2, p.hub_damping_N_m_s,      p.torque_gain_N_m_per_V,
          p.payload_mass_kg,   p.payload_inertia_kg_m2,  p.modal_damping_ratio};
}

// Bit for bit, so that a plant differing in the last bit of one parameter gets its own
// model, as it would in a run of its own.
bool same_arm(const plant::ArmParams& a, const plant::ArmParams& b) {
  const std::array<double, 9> va = arm_values(a), vb = arm_values(b);
  return a.modes == b.modes && std::memcmp(va.data(), vb.data(), sizeof va) == 0;
}

}  // namespace

void set_run_farm(RunFarm* farm) {
  installed.store(farm);
}

RunFarm* run_farm() {
  return installed.load();
}

unsigned oracle_threads() {
  const unsigned cores = std::max(1U, std::thread::hardware_concurrency());
  const RunFarm* farm = run_farm();
  if (farm == nullptr) return cores;
  return static_cast<unsigned>(std::clamp<std::size_t>(farm->capacity(), cores, 4096));
}

std::vector<sim::SimulationResult> run_locally(const std::vector<archive::RunKey>& keys,
                                               unsigned threads) {
  // A batch usually shares one plant (a sweep, a data set chunk) or a few (a robust set):
  // each distinct plant is assembled once.
  std::vector<std::unique_ptr<plant::ArmModel>> models;
  std::vector<std::unique_ptr<control::ControlLaw>> laws;
  std::vector<sim::SimulationTask> tasks;
  tasks.reserve(keys.size());
  for (const archive::RunKey& key : keys) {
    if (!key.archivable()) {
      throw std::invalid_argument("run_locally: a run that records a trajectory has no key");
    }
    const auto model = std::find_if(
        models.begin(), models.end(),
        [&](const std::unique_ptr<plant::ArmModel>& m) { return same_arm(m->params, key.arm); });
    const plant::ArmModel* m = nullptr;
    if (model != models.end()) {
      m = model->get();
    } else {
      models.push_back(std::make_unique<plant::ArmModel>(plant::build_arm(key.arm)));
      m = models.back().get();
    }
    laws.push_back(control::make_law(key.law, key.gains));
    tasks.push_back({m, laws.back().get(), key.options});
  }
  return sim::simulate_batch(tasks, sim::BatchOptions{threads});
}

data::ChunkEvaluator farm_evaluator(RunFarm& farm) {
  return [&farm](const data::GenerateOptions& options,
                 const std::vector<std::vector<double>>& points) {
    std::vector<archive::RunKey> keys(points.size());
    for (std::size_t i = 0; i < points.size(); ++i) {
      keys[i].arm = data::pattern_plant(options, points[i]);
      keys[i].law = options.law;
      keys[i].gains = data::pattern_gains(points[i]);
      keys[i].options = data::pattern_options(options, points[i]);
    }
    const std::vector<sim::SimulationResult> runs = farm.run(keys);
    std::vector<data::PatternResult> rows;
    rows.reserve(runs.size());
    for (const sim::SimulationResult& r : runs) rows.push_back(data::pattern_result(options, r));
    return rows;
  };
}

}  // namespace flextune::tune
