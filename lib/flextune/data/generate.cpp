#include <flextune/data/generate.hpp>

#include <flextune/control/law.hpp>
#include <flextune/io/atomic_file.hpp>
#include <flextune/io/json_file.hpp>
#include <flextune/sim/batch_oracle.hpp>
#include <flextune/sim/simulator.hpp>
#include <flextune/util/number_text.hpp>

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <exception>
#include <limits>
#include <memory>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace flextune::data {

namespace {

constexpr double kPi = 3.14159265358979323846;

}  // namespace

void GenerateOptions::validate() const {
  if (n == 0) throw std::invalid_argument("data set size n = 0: must be > 0");
  if (n > 10'000'000) {
    throw std::invalid_argument("data set size n = " + std::to_string(n) + ": at most 1e7");
  }
  const auto expected = Domain::arm_default().names();
  if (domain.names() != expected) {
    throw std::invalid_argument(
        "the generator's domain must have the variables theta_ref_deg, payload_kg, kp, kd, "
        "kvc in this order");
  }
  domain.validate();
  if (domain.variables[1].lower < 0) {
    throw std::invalid_argument("domain payload_kg lower bound " +
                                util::number_text(domain.variables[1].lower) + ": must be >= 0");
  }
  if (!(std::isfinite(t_final_s) && t_final_s > 0)) {
    throw std::invalid_argument("t_final_s = " + util::number_text(t_final_s) +
                                ": must be finite and > 0");
  }
  if (!(max_abs_command_V > 0)) {
    throw std::invalid_argument("max_abs_command_V = " + util::number_text(max_abs_command_V) +
                                ": must be > 0 (infinity: no saturation)");
  }
  if (record_metrics && domain.variables[0].lower <= 0 && domain.variables[0].upper >= 0) {
    throw std::invalid_argument("domain theta_ref_deg [" +
                                util::number_text(domain.variables[0].lower) + ", " +
                                util::number_text(domain.variables[0].upper) +
                                "]: must not contain 0 when the metrics are recorded (they are "
                                "relative to the step)");
  }
  if (!(eval_time_limit_s > 0)) {
    throw std::invalid_argument("eval_time_limit_s = " + util::number_text(eval_time_limit_s) +
                                ": must be > 0 (infinity: no limit)");
  }
  if (retries > kMaxRetries) {
    throw std::invalid_argument("retries = " + std::to_string(retries) + ": at most " +
                                std::to_string(kMaxRetries));
  }
  if (!(checkpoint_interval_s > 0)) {
    throw std::invalid_argument(
        "checkpoint_interval_s = " + util::number_text(checkpoint_interval_s) + ": must be > 0");
  }
  if (design == DesignKind::sobol && domain.size() > kSobolMaxDimensions) {
    throw std::invalid_argument("sobol design: too many dimensions");
  }
  shard.validate(n);
  plant.validate();
  (void)control::make_law(law, control::Gains{});  // throws on an unknown name
}

nlohmann::json plant_provenance(const plant::ArmParams& p) {
  return {{"L", p.link_length_m},
          {"EI", p.flexural_rigidity_N_m2},
          {"rho", p.mass_per_length_kg_m},
          {"Jh", p.hub_inertia_kg_m2},
          {"bv", p.hub_damping_N_m_s},
          {"ku", p.torque_gain_N_m_per_V},
          {"Jt", p.payload_inertia_kg_m2},
          {"zeta", p.modal_damping_ratio},
          {"N", p.modes}};
}

nlohmann::json integrator_provenance(const sim::IntegratorSettings& s) {
  return {{"method", ode::method_name(s.method)},
          {"erk_table", s.erk_table},
          {"relative_tolerance", s.relative_tolerance},
          {"absolute_tolerance", s.absolute_tolerance},
          {"max_steps", s.max_steps}};
}

sim::IntegratorSettings generator_integrator() {
  return sim::SimulationOptions{}.integrator;
}

const std::vector<sim::Metric>& recorded_metrics() {
  static const std::vector<sim::Metric> metrics = [] {
    std::vector<sim::Metric> v;
    for (sim::Metric m : sim::all_metrics()) {
      if (m != sim::Metric::criterion) v.push_back(m);
    }
    return v;
  }();
  return metrics;
}

const std::vector<std::string>& recorded_metric_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> v;
    for (sim::Metric m : recorded_metrics()) v.emplace_back(sim::metric_name(m));
    return v;
  }();
  return names;
}

nlohmann::json actuator_limit_provenance(double max_abs_command_V) {
  // null, not a JSON number: a sidecar read back must compare equal.
  return io::json_number(max_abs_command_V);
}

// "integrator" records what the rows were computed with, so that a model trained on them
// can be checked against the integrator it is used with. check_resumable compares it:
// the default oracle changed (ARKODE to dop853), and a data set begun with one must not
// be finished with the other; a sidecar that records none was begun with ARKODE.
namespace {

// What decides a row's values besides its point: shared by the sidecar's recipe and the
// farm's check of its workers, so that the two cannot drift apart.
nlohmann::json evaluation_fields(const GenerateOptions& o) {
  return {{"flextune_version", kFlextuneVersion},
          {"plant", plant_provenance(o.plant)},
          {"law", o.law},
          {"t_final_s", o.t_final_s},
          {"metrics",
           o.record_metrics ? nlohmann::json(recorded_metric_names()) : nlohmann::json::array()},
          {"u_max_V", actuator_limit_provenance(o.max_abs_command_V)},
          {"integrator", integrator_provenance(generator_integrator())}};
}

}  // namespace

nlohmann::json generation_provenance(const GenerateOptions& o) {
  nlohmann::json p = evaluation_fields(o);
  p.update({{"format_version", kDatasetFormatVersion},
            {"generator", "flextune dataset"},
            {"design", design_name(o.design)},
            {"seed", o.seed},
            {"n", o.n},
            {"input_names", o.domain.names()},
            {"domain", o.domain.to_json()},
            {"criterion", kCriterionDescription}});
  if (!o.shard.whole()) p["shard"] = shard_provenance(o.shard, o.n);
  return p;
}

nlohmann::json evaluation_provenance(const GenerateOptions& o) {
  nlohmann::json p = evaluation_fields(o);
  p["eval_time_limit_s"] =
      std::isfinite(o.eval_time_limit_s) ? nlohmann::json(o.eval_time_limit_s) : nlohmann::json();
  p["retries"] = o.retries;
  return p;
}

std::filesystem::path lock_path(const std::filesystem::path& out) {
  return io::write_target(out).string() + ".lock";
}

std::optional<io::FileLock> lock_output(const GenerateOptions& o) {
  if (o.out.empty() || o.out_lock == GenerateOptions::OutLock::held_by_caller) return {};
  io::check_writable(o.out, "data set file");
  return std::optional<io::FileLock>(std::in_place, lock_path(o.out),
                                     o.out_lock == GenerateOptions::OutLock::wait,
                                     "data set " + o.out.string());
}

std::vector<std::vector<double>> design_points(const GenerateOptions& o) {
  auto points = unit_design(o.design, o.n, o.domain.size(), o.seed);
  for (auto& p : points) p = o.domain.from_unit(p);
  return points;
}

namespace {

struct Row : PatternResult {
  bool done = false;
};

// Compares the recorded provenance with this run's, naming the first differing field.
void check_resumable(const nlohmann::json& recorded, const nlohmann::json& wanted,
                     const std::string& meta) {
  for (const char* key :
       {"format_version", "design", "seed", "n", "input_names", "domain", "plant", "law",
        "t_final_s", "metrics", "u_max_V", "integrator", "adaptive", "shard"}) {
    const nlohmann::json a = recorded.contains(key) ? recorded[key] : nlohmann::json();
    const nlohmann::json b = wanted.contains(key) ? wanted[key] : nlohmann::json();
    if (a != b) {
      throw std::invalid_argument(meta + ": cannot resume: '" + key + "' is " + a.dump() +
                                  " there but " + b.dump() +
                                  " in this run (delete the data set or choose another --out)");
    }
  }
}

Dataset assemble(const GenerateOptions& o, const nlohmann::json& provenance,
                 const std::vector<std::vector<double>>& points, const std::vector<Row>& rows) {
  Dataset d;
  d.domain = o.domain;
  d.provenance = provenance;
  d.source = o.out.string();
  if (o.record_metrics) {
    d.metric_names = recorded_metric_names();
    d.metric_values.assign(d.metric_names.size(), {});
  }
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (!rows[i].done) continue;
    d.inputs.push_back(points[i]);
    d.criterion.push_back(rows[i].criterion);
    d.stable.push_back(rows[i].stable ? 1 : 0);
    d.index.push_back(static_cast<std::int64_t>(i));
    d.reason.push_back(rows[i].reason);
    for (std::size_t m = 0; m < d.metric_values.size(); ++m) {
      d.metric_values[m].push_back(rows[i].metrics[m]);
    }
  }
  return d;
}

}  // namespace

Dataset generate(const GenerateOptions& o, const ProgressCallback& progress,
                 GenerateSummary* summary) {
  o.validate();
  return evaluate_points(o, design_points(o), generation_provenance(o), false, progress, summary);
}

sim::SimulationOptions pattern_options(const GenerateOptions& o, const std::vector<double>& x) {
  sim::SimulationOptions so;
  so.theta_ref_rad = x[0] * kPi / 180.0;
  so.t_final_s = o.t_final_s;
  so.max_abs_command_V = o.max_abs_command_V;
  so.secondary_criteria = false;
  so.wall_time_limit_s = o.eval_time_limit_s;
  if (o.record_metrics) sim::enable_metrics(so, sim::all_metrics());
  return so;
}

plant::ArmParams pattern_plant(const GenerateOptions& o, const std::vector<double>& x) {
  plant::ArmParams params = o.plant;
  params.payload_mass_kg = x[1];
  return params;
}

control::Gains pattern_gains(const std::vector<double>& x) {
  return control::Gains{x[2], x[3], x[4]};
}

PatternResult pattern_result(const GenerateOptions& o, const sim::SimulationResult& r) {
  PatternResult row;
  row.stable = r.stable && std::isfinite(r.criteria.criterion);
  row.criterion = row.stable ? r.criteria.criterion : std::numeric_limits<double>::infinity();
  if (!row.stable) row.reason = r.stable ? "non-finite criterion" : r.reason;
  if (r.failed) {
    row.failed = true;
    row.criterion = std::numeric_limits<double>::quiet_NaN();
    row.reason = std::string(kFailedPrefix) + r.reason;
  }
  if (o.record_metrics) {
    for (sim::Metric m : recorded_metrics()) {
      row.metrics.push_back(sim::metric_value(r.criteria, m));
    }
  }
  return row;
}

// The chunk's runs go to the batch oracle together (sim/batch_oracle.hpp: several runs per
// core, each lane bit for bit the single run, so the rows do not depend on who computed
// them nor with what others); with the metrics recorded it runs them one by one.
std::vector<PatternResult> evaluate_chunk(const GenerateOptions& o,
                                          const std::vector<std::vector<double>>& points) {
  std::vector<plant::ArmModel> models;
  std::vector<std::unique_ptr<control::ControlLaw>> laws;
  std::vector<sim::SimulationTask> tasks;
  models.reserve(points.size());
  laws.reserve(points.size());
  tasks.reserve(points.size());
  for (const auto& x : points) {
    models.push_back(plant::build_arm(pattern_plant(o, x)));
    laws.push_back(control::make_law(o.law, pattern_gains(x)));
    tasks.push_back({nullptr, laws.back().get(), pattern_options(o, x)});
  }
  for (std::size_t i = 0; i < tasks.size(); ++i) tasks[i].model = &models[i];
  // One thread: the generator's threads (and ranks) each evaluate their own chunk.
  const std::vector<sim::SimulationResult> runs = sim::simulate_batch(tasks);
  std::vector<PatternResult> results;
  results.reserve(points.size());
  for (const sim::SimulationResult& r : runs) results.push_back(pattern_result(o, r));
  return results;
}

std::vector<PatternResult> evaluate_keeping_rows(const GenerateOptions& o,
                                                 const ChunkEvaluator& evaluator,
                                                 const std::vector<std::vector<double>>& points,
                                                 std::exception_ptr* failure) {
  const auto run = [&](const std::vector<std::vector<double>>& x) {
    return evaluator ? evaluator(o, x) : evaluate_chunk(o, x);
  };
  // Each failed evaluation alone again, up to o.retries times; an exception here is the
  // chunk's failure as any other.
  const auto retry = [&](std::vector<PatternResult> results,
                         const std::vector<std::vector<double>>& x) {
    for (std::size_t k = 0; k < results.size() && o.retries > 0; ++k) {
      unsigned attempts = 1;
      while (results[k].failed && attempts <= o.retries) {
        std::vector<PatternResult> again = run({x[k]});
        ++attempts;
        results[k] = std::move(again.at(0));
      }
      if (results[k].failed) {
        results[k].reason += " (" + std::to_string(attempts) + " attempts)";
      }
    }
    return results;
  };
  *failure = nullptr;
  try {
    return retry(run(points), points);
  } catch (...) {
    if (points.size() == 1) {
      *failure = std::current_exception();
      return {};
    }
  }
  // A batch oracle fails as a whole; one point at a time tells which point failed, and
  // keeps the rows before it (a rare path: it costs at most one chunk again).
  std::vector<PatternResult> kept;
  for (const auto& x : points) {
    try {
      std::vector<PatternResult> one = retry(run({x}), {x});
      kept.push_back(std::move(one.at(0)));
    } catch (...) {
      *failure = std::current_exception();
      break;
    }
  }
  return kept;
}

std::size_t guided_chunk_size(std::size_t remaining, std::size_t workers, std::size_t min_chunk,
                              std::size_t k) {
  const std::size_t share = std::max<std::size_t>(1, k * std::max<std::size_t>(1, workers));
  const std::size_t guided = (remaining + share - 1) / share;
  return std::min(remaining, std::max(guided, std::max<std::size_t>(1, min_chunk)));
}

namespace {

// A chunk taken by this process's threads: small, so that a stop or a checkpoint finds
// few patterns in flight (a chunk's rows arrive together), and one pack of the batch
// oracle's 8 lanes. Larger chunks let lanes refill as runs end (bench_simulation:
// BM_Batch/2/8 costs ~7 % more per run than /2/40), but deliver rows in fewer, later
// pieces (progress and stops are per chunk).
constexpr std::size_t kMaxThreadChunk = 8;

// The indices of one run, handed out in chunks, and the rows delivered back; the
// coordinating loop waits on `changed`.
class RunQueue final : public ChunkQueue {
 public:
  RunQueue(std::vector<std::size_t> todo, const std::vector<std::vector<double>>& points,
           std::vector<Row>& rows, std::size_t ranks)
      : todo_(std::move(todo)), points_(points), rows_(rows) {
    per_rank.assign(ranks, 0);
    for (const Row& r : rows_) {
      if (r.done && r.failed) ++failed;
      if (r.done && !r.stable && !r.failed) ++unstable;
    }
  }

  std::vector<std::size_t> take(std::size_t max_size) override {
    std::lock_guard<std::mutex> lock(mutex);
    if (stop.load()) return {};
    const std::size_t k = std::min(max_size, todo_.size() - next_);
    std::vector<std::size_t> chunk(todo_.begin() + static_cast<std::ptrdiff_t>(next_),
                                   todo_.begin() + static_cast<std::ptrdiff_t>(next_ + k));
    next_ += k;
    return chunk;
  }
  std::size_t remaining() const override {
    std::lock_guard<std::mutex> lock(mutex);
    return todo_.size() - next_;
  }
  const std::vector<double>& point(std::size_t index) const override { return points_[index]; }
  void deliver(const std::vector<std::size_t>& indices, std::vector<PatternResult> results,
               std::size_t worker) override {
    std::lock_guard<std::mutex> lock(mutex);
    for (std::size_t k = 0; k < indices.size() && k < results.size(); ++k) {
      Row& row = rows_[indices[k]];
      static_cast<PatternResult&>(row) = std::move(results[k]);
      row.done = true;
      ++finished;
      if (row.failed) ++failed;
      if (!row.stable && !row.failed) ++unstable;
      if (worker < per_rank.size()) ++per_rank[worker];
    }
    changed.notify_all();
  }
  bool stopping() const override { return stop.load(); }

  /// Records the first failure and stops the run.
  void fail(std::exception_ptr e) {
    std::lock_guard<std::mutex> lock(mutex);
    if (!failure) failure = e;
    stop = true;
    changed.notify_all();
  }
  std::size_t size() const { return todo_.size(); }

  mutable std::mutex mutex;
  std::condition_variable changed;
  std::atomic<bool> stop{false};
  std::size_t finished = 0;  // guarded by mutex, as are the three below
  std::size_t unstable = 0;
  std::size_t failed = 0;
  std::vector<std::size_t> per_rank;
  std::exception_ptr failure;

 private:
  const std::vector<std::size_t> todo_;
  std::size_t next_ = 0;
  const std::vector<std::vector<double>>& points_;
  std::vector<Row>& rows_;
};

}  // namespace

Dataset evaluate_points(const GenerateOptions& o, const std::vector<std::vector<double>>& points,
                        const nlohmann::json& provenance, bool later_rows_allowed,
                        const ProgressCallback& progress, GenerateSummary* summary) {
  o.validate();
  if (later_rows_allowed && !o.shard.whole()) {
    // A staged design chooses each stage from all rows of the earlier ones.
    throw std::invalid_argument("shard " + o.shard.text() +
                                ": a design made in stages cannot be split into parts");
  }
  // Held for the whole run: declared before everything else here, so released after the
  // last checkpoint is written.
  const std::optional<io::FileLock> out_lock = lock_output(o);
  const auto start = std::chrono::steady_clock::now();
  const std::size_t n = points.size();
  // The part of the design this run computes: all of it unless it is a shard.
  const std::size_t first = o.shard.whole() ? 0 : o.shard.first(n);
  const std::size_t end = o.shard.whole() ? n : o.shard.end(n);
  std::vector<Row> rows(n);
  std::size_t later_rows = 0;  // rows of a later stage (later_rows_allowed only)

  std::size_t resumed = 0;
  std::vector<char> retried(n, 0);  // saved failed rows computed again (retry_failed)
  const bool to_disk = !o.out.empty();
  if (to_disk) {
    const auto meta = sidecar_path(o.out);
    if (std::filesystem::exists(o.out)) {
      if (!std::filesystem::exists(meta)) {
        throw std::invalid_argument(o.out.string() + " exists without its sidecar " +
                                    meta.string() +
                                    ": refusing to overwrite it (delete it or choose another "
                                    "--out)");
      }
      // A version-1 sidecar records neither metrics nor saturation, and had neither.
      const nlohmann::json recorded = upgraded_provenance(io::read_json_file(meta));
      check_resumable(recorded, provenance, meta.string());
      const Dataset old = load_dataset(o.out);
      std::vector<const std::vector<double>*> metric_columns;
      if (o.record_metrics) {
        for (const std::string& name : recorded_metric_names()) {
          metric_columns.push_back(old.metric_column(name));
        }
      }
      for (std::size_t r = 0; r < old.size(); ++r) {
        const std::int64_t idx = old.index[r];
        if (later_rows_allowed && idx >= static_cast<std::int64_t>(n)) {
          ++later_rows;
          continue;
        }
        if (idx < static_cast<std::int64_t>(first) || idx >= static_cast<std::int64_t>(end)) {
          throw std::invalid_argument(
              o.out.string() + ": line " + std::to_string(r + 2) + ": index " +
              std::to_string(idx) + " is not a design index of this run" +
              (o.shard.whole() ? std::string()
                               : " (shard " + o.shard.text() + " holds " + std::to_string(first) +
                                     " to " + std::to_string(end - 1) + ")"));
        }
        // Exact comparison is right: both come from the same design and CSV numbers are
        // written in shortest round-trip form.
        if (old.inputs[r] != points[static_cast<std::size_t>(idx)]) {
          throw std::invalid_argument(o.out.string() + ": line " + std::to_string(r + 2) +
                                      ": inputs differ from design point " + std::to_string(idx) +
                                      " (the file was edited or made by another version)");
        }
        Row& row = rows[static_cast<std::size_t>(idx)];
        if (o.retry_failed && old.failed(r)) {
          retried[static_cast<std::size_t>(idx)] = 1;  // left to compute, its place empty
          continue;
        }
        row.criterion = old.criterion[r];
        row.stable = old.stable[r] == 1;
        row.failed = old.failed(r);
        row.reason = old.reason[r];
        row.done = true;
        // The sidecar listed these metrics (check_resumable), so the file has them.
        for (std::size_t m = 0; m < metric_columns.size(); ++m) {
          row.metrics.push_back((*metric_columns[m])[r]);
        }
        ++resumed;
      }
    } else {
      io::write_json_file(meta, provenance);
    }
  }

  std::vector<std::size_t> todo;
  for (std::size_t i = first; i < end; ++i) {
    if (!rows[i].done) todo.push_back(i);
  }
  const std::size_t ranks = o.farm ? o.farm->ranks() : 1;
  if (later_rows > 0) {
    // A staged design writes stage k + 1 only after stage k is complete; anything else
    // means the file was edited.
    if (!todo.empty()) {
      throw std::invalid_argument(o.out.string() + ": holds rows of a later stage but " +
                                  std::to_string(todo.size()) +
                                  " of this stage are missing (the file was edited)");
    }
    // Complete, and the file already holds more: leave it as it is.
    Dataset result = assemble(o, provenance, points, rows);
    if (summary) {
      *summary = GenerateSummary{};
      summary->resumed_rows = resumed;
      summary->failed_rows = result.failed_count();
      summary->complete = true;
      summary->ranks = ranks;
      summary->patterns_per_rank.assign(ranks, 0);
      summary->wall_time_s =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    }
    return result;
  }
  unsigned threads = o.threads ? o.threads : std::max(1U, std::thread::hardware_concurrency());
  threads =
      static_cast<unsigned>(std::min<std::size_t>(threads, std::max<std::size_t>(1, todo.size())));
  if (o.farm && !o.threads_evaluate) threads = 0;
  const std::size_t part_size = end - first;

  RunQueue queue(std::move(todo), points, rows, ranks);
  const std::size_t workers = threads + (o.farm ? o.farm->workers() : 0);

  const auto worker = [&]() {
    while (!queue.stopping()) {
      const std::vector<std::size_t> chunk =
          queue.take(std::min(kMaxThreadChunk, guided_chunk_size(queue.remaining(), workers, 1)));
      if (chunk.empty()) break;
      std::vector<std::vector<double>> x;
      x.reserve(chunk.size());
      for (std::size_t i : chunk) x.push_back(points[i]);
      std::exception_ptr failure;
      std::vector<PatternResult> results = evaluate_keeping_rows(o, o.evaluator, x, &failure);
      queue.deliver(chunk, std::move(results), 0);
      if (failure) {
        queue.fail(failure);
        return;
      }
    }
  };

  std::vector<std::thread> pool;
  pool.reserve(threads + 1);
  if (queue.size() > 0) {
    for (unsigned t = 0; t < threads; ++t) pool.emplace_back(worker);
    if (o.farm) {
      pool.emplace_back([&] {
        try {
          o.farm->serve(queue, o);
        } catch (...) {
          queue.fail(std::current_exception());
        }
      });
    }
  }

  const auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  const auto checkpoint = [&](const std::vector<Row>& snapshot) {
    if (!to_disk) return;
    try {
      save_dataset(assemble(o, provenance, points, snapshot), o.out);
    } catch (const std::exception& e) {
      throw std::runtime_error("saving the data set " + o.out.string() +
                               " failed (the last checkpoint written stays, and a rerun "
                               "resumes from it): " +
                               e.what());
    }
  };
  // Anything the coordinating loop throws (a checkpoint on a full disk, the progress
  // callback) must not leave it while workers are joinable (std::terminate): it stops
  // them, and is rethrown once they are joined.
  std::exception_ptr coordinator_failure;
  try {
    std::unique_lock<std::mutex> lock(queue.mutex);
    std::size_t reported = 0;
    double last_checkpoint_s = elapsed();
    std::size_t checkpointed = 0;
    while (true) {
      queue.changed.wait_for(lock, std::chrono::milliseconds(200), [&] {
        return queue.finished != reported || queue.stop.load() || queue.finished == queue.size();
      });
      const bool all_done = queue.finished == queue.size();
      if (queue.finished != reported && progress) {
        reported = queue.finished;
        const Progress p{resumed + queue.finished, part_size,    resumed,
                         queue.unstable,           queue.failed, elapsed()};
        lock.unlock();
        const bool go_on = progress(p);
        lock.lock();
        if (!go_on) queue.stop = true;
      }
      reported = queue.finished;
      if (queue.stop.load() || all_done) break;
      if (to_disk && queue.finished != checkpointed &&
          elapsed() - last_checkpoint_s >= o.checkpoint_interval_s) {
        const std::vector<Row> snapshot = rows;
        checkpointed = queue.finished;
        lock.unlock();
        checkpoint(snapshot);
        lock.lock();
        last_checkpoint_s = elapsed();
      }
    }
  } catch (...) {
    coordinator_failure = std::current_exception();
    queue.stop = true;
  }
  for (auto& t : pool) t.join();
  // Written also after a failure or a stop, so no finished row is lost (after a failed
  // checkpoint too: the condition may have passed, and if not, the previous file stays).
  std::string save_error;
  try {
    checkpoint(rows);
  } catch (const std::exception& e) {
    save_error = e.what();
  }
  // The first cause is reported: a pattern's error keeps its type (it decides the exit
  // code), with a failed save appended so that neither hides the other.
  if (queue.failure) {
    if (save_error.empty()) std::rethrow_exception(queue.failure);
    try {
      std::rethrow_exception(queue.failure);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string(e.what()) + "; and " + save_error);
    } catch (const std::exception& e) {
      throw std::runtime_error(std::string(e.what()) + "; and " + save_error);
    }
  }
  if (coordinator_failure) std::rethrow_exception(coordinator_failure);
  if (!save_error.empty()) throw std::runtime_error(save_error);

  Dataset result = assemble(o, provenance, points, rows);
  if (summary) {
    summary->resumed_rows = resumed;
    summary->computed_rows = queue.finished;
    summary->retried_rows = 0;
    for (std::size_t i = 0; i < n; ++i) summary->retried_rows += retried[i] && rows[i].done;
    summary->failed_rows = result.failed_count();
    summary->complete = result.size() == part_size;
    summary->wall_time_s = elapsed();
    summary->threads = threads;
    summary->ranks = ranks;
    summary->patterns_per_rank = queue.per_rank;
  }
  return result;
}

}  // namespace flextune::data
