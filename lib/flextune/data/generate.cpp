#include <flextune/data/generate.hpp>

#include <flextune/control/law.hpp>
#include <flextune/io/atomic_file.hpp>
#include <flextune/io/json_file.hpp>
#include <flextune/sim/simulator.hpp>
#include <flextune/util/number_text.hpp>

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <exception>
#include <limits>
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
  if (!(checkpoint_interval_s > 0)) {
    throw std::invalid_argument(
        "checkpoint_interval_s = " + util::number_text(checkpoint_interval_s) + ": must be > 0");
  }
  if (design == DesignKind::sobol && domain.size() > kSobolMaxDimensions) {
    throw std::invalid_argument("sobol design: too many dimensions");
  }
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
  return std::isfinite(max_abs_command_V) ? nlohmann::json(max_abs_command_V)
                                          : nlohmann::json(nullptr);
}

// "integrator" records what the rows were computed with, so that a model trained on them
// can be checked against the integrator it is used with. check_resumable does not
// compare it: the generator has no integrator option, so within one flextune version it
// cannot differ, and a sidecar written before it was recorded still resumes (the
// checkpoint then adds it).
nlohmann::json generation_provenance(const GenerateOptions& o) {
  return {{"format_version", kDatasetFormatVersion},
          {"generator", "flextune dataset"},
          {"flextune_version", kFlextuneVersion},
          {"design", design_name(o.design)},
          {"seed", o.seed},
          {"n", o.n},
          {"input_names", o.domain.names()},
          {"domain", o.domain.to_json()},
          {"plant", plant_provenance(o.plant)},
          {"law", o.law},
          {"t_final_s", o.t_final_s},
          {"metrics",
           o.record_metrics ? nlohmann::json(recorded_metric_names()) : nlohmann::json::array()},
          {"u_max_V", actuator_limit_provenance(o.max_abs_command_V)},
          {"integrator", integrator_provenance(generator_integrator())},
          {"criterion", kCriterionDescription}};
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

struct Row {
  double criterion = 0;
  bool stable = false;
  bool done = false;
  std::string reason;           ///< why an unstable run ended; "" when stable
  std::vector<double> metrics;  ///< recorded_metrics() order; empty unless recorded
};

// Compares the recorded provenance with this run's, naming the first differing field.
void check_resumable(const nlohmann::json& recorded, const nlohmann::json& wanted,
                     const std::string& meta) {
  for (const char* key : {"format_version", "design", "seed", "n", "input_names", "domain", "plant",
                          "law", "t_final_s", "metrics", "u_max_V", "adaptive"}) {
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

Dataset evaluate_points(const GenerateOptions& o, const std::vector<std::vector<double>>& points,
                        const nlohmann::json& provenance, bool later_rows_allowed,
                        const ProgressCallback& progress, GenerateSummary* summary) {
  o.validate();
  // Held for the whole run: declared before everything else here, so released after the
  // last checkpoint is written.
  const std::optional<io::FileLock> out_lock = lock_output(o);
  const auto start = std::chrono::steady_clock::now();
  const std::size_t n = points.size();
  std::vector<Row> rows(n);
  std::size_t later_rows = 0;  // rows of a later stage (later_rows_allowed only)

  std::size_t resumed = 0;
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
        if (idx < 0 || idx >= static_cast<std::int64_t>(n)) {
          throw std::invalid_argument(o.out.string() + ": line " + std::to_string(r + 2) +
                                      ": index " + std::to_string(idx) +
                                      " is not a design index of this run");
        }
        // Exact comparison is right: both come from the same design and CSV numbers are
        // written in shortest round-trip form.
        if (old.inputs[r] != points[static_cast<std::size_t>(idx)]) {
          throw std::invalid_argument(o.out.string() + ": line " + std::to_string(r + 2) +
                                      ": inputs differ from design point " + std::to_string(idx) +
                                      " (the file was edited or made by another version)");
        }
        Row& row = rows[static_cast<std::size_t>(idx)];
        row = {old.criterion[r], old.stable[r] == 1, true, old.reason[r], {}};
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
  for (std::size_t i = 0; i < n; ++i) {
    if (!rows[i].done) todo.push_back(i);
  }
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
      summary->complete = true;
      summary->wall_time_s =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    }
    return result;
  }
  unsigned threads = o.threads ? o.threads : std::max(1U, std::thread::hardware_concurrency());
  threads =
      static_cast<unsigned>(std::min<std::size_t>(threads, std::max<std::size_t>(1, todo.size())));

  std::mutex mutex;
  std::condition_variable finished_cv;
  std::atomic<std::size_t> next{0};
  std::atomic<bool> stop{false};
  std::size_t finished = 0;  // guarded by mutex
  std::size_t unstable = 0;
  for (const Row& r : rows) unstable += (r.done && !r.stable) ? 1 : 0;
  std::exception_ptr failure;

  const auto worker = [&]() {
    while (!stop.load()) {
      const std::size_t k = next.fetch_add(1);
      if (k >= todo.size()) break;
      const std::size_t i = todo[k];
      Row row;
      try {
        const auto& x = points[i];
        plant::ArmParams params = o.plant;
        params.payload_mass_kg = x[1];
        const plant::ArmModel model = plant::build_arm(params);
        const auto law = control::make_law(o.law, control::Gains{x[2], x[3], x[4]});
        sim::SimulationOptions so;
        so.theta_ref_rad = x[0] * kPi / 180.0;
        so.t_final_s = o.t_final_s;
        so.max_abs_command_V = o.max_abs_command_V;
        so.secondary_criteria = false;
        if (o.record_metrics) sim::enable_metrics(so, sim::all_metrics());
        const sim::SimulationResult r = sim::simulate(model, *law, so);
        row.stable = r.stable && std::isfinite(r.criteria.criterion);
        row.criterion = row.stable ? r.criteria.criterion : std::numeric_limits<double>::infinity();
        if (!row.stable) row.reason = r.stable ? "non-finite criterion" : r.reason;
        if (o.record_metrics) {
          for (sim::Metric m : recorded_metrics()) {
            row.metrics.push_back(sim::metric_value(r.criteria, m));
          }
        }
        row.done = true;
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        if (!failure) failure = std::current_exception();
        stop = true;
        finished_cv.notify_all();
        return;
      }
      std::lock_guard<std::mutex> lock(mutex);
      rows[i] = row;
      ++finished;
      if (!row.stable) ++unstable;
      finished_cv.notify_all();
    }
  };

  std::vector<std::thread> pool;
  pool.reserve(threads);
  for (unsigned t = 0; t < threads && !todo.empty(); ++t) pool.emplace_back(worker);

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
    std::unique_lock<std::mutex> lock(mutex);
    std::size_t reported = 0;
    double last_checkpoint_s = elapsed();
    std::size_t checkpointed = 0;
    while (true) {
      finished_cv.wait_for(lock, std::chrono::milliseconds(200), [&] {
        return finished != reported || stop.load() || finished == todo.size();
      });
      const bool all_done = finished == todo.size();
      if (finished != reported && progress) {
        reported = finished;
        const Progress p{resumed + finished, n, resumed, unstable, elapsed()};
        lock.unlock();
        const bool go_on = progress(p);
        lock.lock();
        if (!go_on) stop = true;
      }
      reported = finished;
      if (stop.load() || all_done) break;
      if (to_disk && finished != checkpointed &&
          elapsed() - last_checkpoint_s >= o.checkpoint_interval_s) {
        const std::vector<Row> snapshot = rows;
        checkpointed = finished;
        lock.unlock();
        checkpoint(snapshot);
        lock.lock();
        last_checkpoint_s = elapsed();
      }
    }
  } catch (...) {
    coordinator_failure = std::current_exception();
    stop = true;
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
  if (failure) {
    if (save_error.empty()) std::rethrow_exception(failure);
    try {
      std::rethrow_exception(failure);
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
    summary->computed_rows = finished;
    summary->complete = result.size() == n;
    summary->wall_time_s = elapsed();
    summary->threads = threads;
  }
  return result;
}

}  // namespace flextune::data
