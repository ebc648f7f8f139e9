#include <flextune/io/json_file.hpp>
#include <flextune/io/plant_file.hpp>
#include <flextune/sim/metric.hpp>
#include <flextune/sim/report.hpp>
#include <flextune/tune/schedule.hpp>
#include <flextune/tune/study.hpp>
#include <flextune/util/joined.hpp>
#include <flextune/util/number_text.hpp>
#include <flextune/util/units.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <sstream>
#include <stdexcept>

namespace flextune::tune {
namespace {

using util::number_text;

/// The simulated horizon's cap (s): the criterion's weight e^t overflows beyond 709 s.
constexpr double kMaxHorizon_s = 700.0;
constexpr double kMaxDefaultSurrogateKvc_V_s_per_m2 = 1e7;
/// The canonical order of the tunable gains (TuneRequest::gains follows it).
const std::vector<std::string> kGainNames = {"kp", "kd", "kvc"};
/// The network scales θref and Kvc logarithmically (surrogate/train.hpp's log_offsets): its
/// domain must keep θref > 0 and Kvc + 2e4 > 0.
constexpr double kSurrogateKvcLogOffset = 2e4;

using util::joined;

// The value as the user wrote it, shortened: a message quotes the offending value, not a
// whole object pasted in by mistake.
std::string shown(const nlohmann::json& v) {
  std::string text = v.dump();
  if (text.size() > 60) text = text.substr(0, 57) + "...";
  return text;
}

std::string path_of(const std::string& parent, const std::string& key) {
  return parent.empty() ? key : parent + "." + key;
}

// Reads one study, every message led by the source.
class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void refuse(const std::string& message) const {
    throw std::invalid_argument(source_ + ": " + message);
  }

  void require_object(const nlohmann::json& v, const std::string& path) const {
    if (!v.is_object()) {
      refuse((path.empty() ? "a study" : path) + " must be a JSON object, not " + shown(v));
    }
  }

  // Every key of object `v` (at `path`) is one of `keys`.
  void only_keys(const nlohmann::json& v, const std::string& path,
                 const std::vector<std::string>& keys) const {
    for (const auto& [key, value] : v.items()) {
      if (std::find(keys.begin(), keys.end(), key) == keys.end()) {
        refuse(path + ": unknown key '" + key + "' (expected " + joined(keys) + ")");
      }
    }
  }

  double number(const nlohmann::json& v, const std::string& path) const {
    if (!v.is_number()) refuse(path + " must be a number, not " + shown(v));
    const double x = v.get<double>();
    if (!std::isfinite(x)) refuse(path + " = " + number_text(x) + " must be finite");
    return x;
  }

  int integer(const nlohmann::json& v, const std::string& path, std::int64_t lo,
              std::int64_t hi) const {
    const std::optional<std::int64_t> value = io::json_integer(v);
    if (!value || *value < lo || *value > hi) {
      refuse(path + " must be an integer in " + std::to_string(lo) + ".." + std::to_string(hi) +
             ", not " + shown(v));
    }
    return static_cast<int>(*value);
  }

  std::string text(const nlohmann::json& v, const std::string& path) const {
    if (!v.is_string()) refuse(path + " must be a string, not " + shown(v));
    return v.get<std::string>();
  }

  void check_gain_cap(const std::string& path, const std::string& gain, double value) const {
    const double cap = gain_cap(gain);
    if (std::fabs(value) > cap) {
      refuse(path + " = " + number_text(value) + ": |value| must be <= " + number_text(cap) +
             " (beyond it the simulator's cost grows without bound)");
    }
  }

 private:
  std::string source_;
};

void read_task(const Reader& in, const nlohmann::json& v, TuneRequest& r) {
  in.require_object(v, "task");
  in.only_keys(v, "task", {"theta_ref_deg", "payload_kg"});
  if (v.contains("theta_ref_deg")) {
    const double deg = in.number(v["theta_ref_deg"], "task.theta_ref_deg");
    if (deg == 0) {
      in.refuse(
          "task.theta_ref_deg = 0: must be non-zero (a step of zero has no response to tune)");
    }
    if (!(std::fabs(deg) >= kMinAbsThetaRef_deg && std::fabs(deg) <= kMaxAbsThetaRef_deg)) {
      in.refuse("task.theta_ref_deg = " + number_text(deg) + ": |theta_ref_deg| must be in [" +
                number_text(kMinAbsThetaRef_deg) + ", " + number_text(kMaxAbsThetaRef_deg) + "]");
    }
    r.task.theta_ref_rad = util::deg_to_rad(deg);
  }
  if (v.contains("payload_kg")) {
    const double kg = in.number(v["payload_kg"], "task.payload_kg");
    if (kg < 0) in.refuse("task.payload_kg = " + number_text(kg) + ": must be >= 0");
    r.task.payload_mass_kg = kg;
  }
}

// gains: each of kp, kd, kvc a number (fixed) or {"min": …, "max": …} (tuned).
void read_gains(const Reader& in, const nlohmann::json& v, TuneRequest& r) {
  in.require_object(v, "gains");
  in.only_keys(v, "gains", kGainNames);
  r.gains.clear();
  r.lower.clear();
  r.upper.clear();
  for (const std::string& name : kGainNames) {
    if (!v.contains(name)) continue;  // fixed at the task's default
    const std::string path = path_of("gains", name);
    const nlohmann::json& g = v[name];
    if (g.is_number()) {
      const double value = in.number(g, path);
      in.check_gain_cap(path, name, value);
      set_gain(r.task.gains, name, value);
      continue;
    }
    if (!g.is_object()) {
      in.refuse(path + " must be a number (fixed) or {\"min\": ..., \"max\": ...} (tuned), not " +
                shown(g));
    }
    in.only_keys(g, path, {"min", "max"});
    for (const char* bound : {"min", "max"}) {
      if (!g.contains(bound)) {
        in.refuse(path + ": missing '" + bound + "' (a tuned gain needs both min and max)");
      }
    }
    const double lo = in.number(g["min"], path + ".min");
    const double hi = in.number(g["max"], path + ".max");
    in.check_gain_cap(path + ".min", name, lo);
    in.check_gain_cap(path + ".max", name, hi);
    if (!(lo < hi)) {
      in.refuse(path + ": min " + number_text(lo) + " must be below max " + number_text(hi) +
                " (to fix the gain, give a number instead of a range)");
    }
    r.gains.push_back(name);
    r.lower.push_back(lo);
    r.upper.push_back(hi);
  }
  if (r.gains.empty()) {
    in.refuse(
        "gains: no tuned gain (give at least one of kp, kd, kvc as {\"min\": ..., \"max\": ...})");
  }
}

sim::Metric metric(const Reader& in, const std::string& section, const std::string& name) {
  const std::optional<sim::Metric> m = sim::find_metric(name);
  if (!m) {
    in.refuse(section + ": unknown metric '" + name + "' (metrics: " + sim::metric_name_list() +
              ")");
  }
  return *m;
}

void read_objective(const Reader& in, const nlohmann::json& v, TuneRequest& r) {
  in.require_object(v, "objective");
  if (v.empty()) {
    in.refuse(
        "objective is empty: give at least one metric and its weight, e.g. {\"criterion\": 1}");
  }
  r.objective.clear();
  for (const auto& [name, weight] : v.items()) {
    const std::string path = path_of("objective", name);
    const sim::Metric m = metric(in, "objective", name);
    const double w = in.number(weight, path);
    if (!(w >= 1e-100 && w <= 1e100)) {
      in.refuse(path + " = " + number_text(w) +
                ": a weight must be > 0, within [1e-100, 1e100] (beyond, J overflows or vanishes)");
    }
    r.objective.push_back({m, w});
  }
}

void read_requirements(const Reader& in, const nlohmann::json& v, TuneRequest& r) {
  in.require_object(v, "requirements");
  r.requirements.clear();
  for (const auto& [name, bound] : v.items()) {
    const std::string path = path_of("requirements", name);
    (void)metric(in, "requirements", name);
    const double b = in.number(bound, path);
    // Every metric is >= 0 by definition (DESIGN §9): a negative bound can never hold.
    if (b < 0) {
      in.refuse(path + " = " + number_text(b) +
                ": an upper bound must be >= 0 (the metric is never negative)");
    }
    r.requirements.push_back({name, b});
  }
}

void read_plant(const Reader& in, const std::string& source, const nlohmann::json& v,
                TuneRequest& r) {
  in.require_object(v, "plant");
  if (v.contains("Mt")) {
    in.refuse("plant: 'Mt' is not a plant key in a study: the payload is task.payload_kg");
  }
  io::apply_plant_json(v, source + ": plant", r.arm);
}

// uncertain: {name: {"min": ..., "max": ...} | {"plus_minus": fraction of the nominal}}.
void read_uncertain(const Reader& in, const nlohmann::json& v, const TuneRequest& r,
                    UncertaintySet& set) {
  in.require_object(v, "uncertain");
  if (v.empty()) in.refuse("uncertain is empty: give at least one parameter and its range");
  const auto& names = uncertain_parameter_names();
  const nlohmann::json nominal_plant = io::plant_json(r.arm);
  for (const auto& [name, range] : v.items()) {
    const std::string path = path_of("uncertain", name);
    if (std::find(names.begin(), names.end(), name) == names.end()) {
      in.refuse("uncertain: unknown parameter '" + name + "' (expected " + joined(names) + ")");
    }
    in.require_object(range, path);
    in.only_keys(range, path, {"min", "max", "plus_minus"});
    UncertainParameter p;
    p.name = name;
    if (range.contains("plus_minus")) {
      if (range.contains("min") || range.contains("max")) {
        in.refuse(path + ": give min and max, or plus_minus, not both");
      }
      const double f = in.number(range["plus_minus"], path + ".plus_minus");
      if (!(f > 0 && f < 1)) {
        in.refuse(path + ".plus_minus = " + number_text(f) +
                  ": a fraction of the nominal value in (0, 1)");
      }
      const double nominal =
          name == "payload_kg" ? r.task.payload_mass_kg : nominal_plant[name].get<double>();
      if (!(nominal > 0)) {
        in.refuse(path + ".plus_minus: the nominal value is " + number_text(nominal) +
                  ", so a fraction of it is no range; give min and max");
      }
      p.lower = nominal * (1 - f);
      p.upper = nominal * (1 + f);
    } else {
      for (const char* bound : {"min", "max"}) {
        if (!range.contains(bound)) in.refuse(path + ": missing '" + bound + "'");
      }
      p.lower = in.number(range["min"], path + ".min");
      p.upper = in.number(range["max"], path + ".max");
      if (!(p.lower < p.upper)) {
        in.refuse(path + ": min " + number_text(p.lower) + " must be below max " +
                  number_text(p.upper));
      }
    }
    // Every value of the range must be a plant the simulator takes: its ends bound it.
    for (const double end : {p.lower, p.upper}) {
      try {
        (void)plant_at(r.arm, r.task.payload_mass_kg, {p}, {end});
      } catch (const std::invalid_argument& e) {
        in.refuse(path + " = " + number_text(end) + ": " + e.what());
      }
    }
    set.parameters.push_back(p);
  }
}

// uncertainty_sampling: {"method": grid|lhs|sobol, "samples": M, "corners": bool, "seed": n}.
void read_sampling(const Reader& in, const nlohmann::json& v, UncertaintySet& set) {
  in.require_object(v, "uncertainty_sampling");
  in.only_keys(v, "uncertainty_sampling", {"method", "samples", "corners", "seed"});
  if (v.contains("method")) {
    const std::string name = in.text(v["method"], "uncertainty_sampling.method");
    try {
      set.sampling = parse_sampling(name);
    } catch (const std::invalid_argument& e) {
      in.refuse(std::string("uncertainty_sampling.method: ") + e.what());
    }
  }
  if (v.contains("samples")) {
    set.samples =
        in.integer(v["samples"], "uncertainty_sampling.samples", 1, kMaxUncertaintySamples);
  }
  if (v.contains("corners")) {
    if (!v["corners"].is_boolean()) {
      in.refuse("uncertainty_sampling.corners must be true or false, not " + shown(v["corners"]));
    }
    set.corners = v["corners"].get<bool>();
  }
  if (v.contains("seed")) {
    set.seed = static_cast<std::uint64_t>(
        in.integer(v["seed"], "uncertainty_sampling.seed", 0, 2147483647));
  }
}

// A key that tunes the search of some strategies only is refused with the others, as the
// command line refuses an option without effect.
void check_applies(const Reader& in, const nlohmann::json& j, const std::string& key,
                   Strategy strategy, const std::vector<Strategy>& applies,
                   const std::string& which) {
  if (j.contains(key) && std::find(applies.begin(), applies.end(), strategy) == applies.end()) {
    in.refuse(key + " applies to " + which + " only (the strategy is '" +
              std::string(strategy_name(strategy)) + "')");
  }
}

}  // namespace

const std::vector<std::string>& study_keys() {
  static const std::vector<std::string> keys = {"task",          "gains",
                                                "objective",     "requirements",
                                                "u_max_V",       "plant",
                                                "law",           "t_final_s",
                                                "modes",         "strategy",
                                                "optimizer",     "oracle_budget",
                                                "refine_budget", "surrogate_budget",
                                                "sweep_points",  "uncertain",
                                                "robust",        "uncertainty_sampling",
                                                "schedule",      "learn_batch",
                                                "learn_seed",    "learn_model"};
  return keys;
}

Study parse_study(const nlohmann::json& j, const std::string& source) {
  const Reader in(source);
  in.require_object(j, "");
  for (const auto& [key, value] : j.items()) {
    const auto& keys = study_keys();
    if (std::find(keys.begin(), keys.end(), key) == keys.end()) {
      in.refuse("unknown key '" + key + "' (study keys: " + joined(keys) + ")");
    }
  }

  Study study;
  study.source = j;
  study.source_name = source;
  TuneRequest& r = study.request;
  r.task.gains = control::Gains{600.0, 400.0, 0.0};
  if (j.contains("task")) read_task(in, j["task"], r);
  if (j.contains("gains")) read_gains(in, j["gains"], r);
  if (j.contains("objective")) read_objective(in, j["objective"], r);
  if (j.contains("requirements")) read_requirements(in, j["requirements"], r);
  if (j.contains("u_max_V")) {
    r.u_max_V = in.number(j["u_max_V"], "u_max_V");
    if (!(r.u_max_V > 0)) in.refuse("u_max_V = " + number_text(r.u_max_V) + ": must be > 0");
  }
  if (j.contains("plant")) read_plant(in, source, j["plant"], r);
  if (j.contains("modes")) {
    if (j.contains("plant") && j["plant"].contains("N")) {
      in.refuse("modes and plant.N both give the number of modes: give one");
    }
    r.arm.modes = in.integer(j["modes"], "modes", 1, 5);
  }
  r.arm.payload_mass_kg = r.task.payload_mass_kg;
  if (const std::string why = r.arm.validation_error(); !why.empty()) in.refuse("plant: " + why);
  if (j.contains("law")) {
    r.law = in.text(j["law"], "law");
    const std::vector<std::string> laws = control::law_names();
    if (std::find(laws.begin(), laws.end(), r.law) == laws.end()) {
      in.refuse("law '" + r.law + "' is not one of " + joined(laws));
    }
  }
  if (j.contains("t_final_s")) {
    r.t_final_s = in.number(j["t_final_s"], "t_final_s");
    const double shortest_s = sim::SimulationOptions{}.metrics_interval_s;
    if (!(r.t_final_s >= shortest_s && r.t_final_s <= kMaxHorizon_s)) {
      in.refuse("t_final_s = " + number_text(r.t_final_s) + ": must be in [" +
                number_text(shortest_s) + ", " + number_text(kMaxHorizon_s) +
                "] s (at least one interval of the metrics' grid; the criterion's weight e^t "
                "overflows beyond 709 s)");
    }
  }
  if (j.contains("strategy")) {
    const std::string name = in.text(j["strategy"], "strategy");
    try {
      r.strategy = parse_strategy(name);
    } catch (const std::invalid_argument&) {
      in.refuse("strategy '" + name + "' is not one of " + joined(strategy_names()));
    }
  }
  if (j.contains("optimizer")) {
    const std::string name = in.text(j["optimizer"], "optimizer");
    try {
      r.optimizer = parse_optimizer(name);
    } catch (const std::invalid_argument&) {
      in.refuse("optimizer '" + name + "' is not one of " + joined(optimizer_names()));
    }
    if (r.strategy == Strategy::sweep) {
      in.refuse("optimizer '" + name +
                "': the sweep strategy evaluates a grid of sweep_points on the oracle and uses "
                "no optimizer");
    }
  }
  const Strategy s = r.strategy;
  check_applies(in, j, "oracle_budget", s,
                {Strategy::oracle, Strategy::surrogate_then_oracle, Strategy::learn},
                "strategy oracle, surrogate-then-oracle (its fallback) and learn");
  check_applies(in, j, "learn_batch", s, {Strategy::learn}, "strategy learn");
  check_applies(in, j, "learn_seed", s, {Strategy::learn}, "strategy learn");
  check_applies(in, j, "learn_model", s, {Strategy::learn}, "strategy learn");
  if (s == Strategy::learn && r.optimizer) {
    in.refuse("optimizer '" + std::string(optimizer_name(*r.optimizer)) +
              "': the learn strategy chooses its points itself");
  }
  check_applies(in, j, "refine_budget", s, {Strategy::surrogate_then_oracle},
                "strategy surrogate-then-oracle");
  check_applies(in, j, "surrogate_budget", s,
                {Strategy::surrogate, Strategy::surrogate_then_oracle},
                "strategy surrogate and surrogate-then-oracle");
  if (j.contains("sweep_points") && s != Strategy::sweep && r.optimizer != Optimizer::grid) {
    in.refuse("sweep_points applies to strategy sweep and optimizer grid only");
  }
  if (j.contains("oracle_budget")) {
    // The polish stays automatic: its share of the budget is the tuner's rule.
    r.oracle_budget = in.integer(j["oracle_budget"], "oracle_budget", 1, kMaxOracleBudget);
  }
  if (j.contains("learn_batch")) r.learn_batch = in.integer(j["learn_batch"], "learn_batch", 1, 64);
  if (j.contains("learn_seed")) {
    r.learn_seed =
        static_cast<unsigned long long>(in.integer(j["learn_seed"], "learn_seed", 0, 2147483647));
  }
  if (j.contains("learn_model")) {
    const std::string name = in.text(j["learn_model"], "learn_model");
    try {
      r.learn_model = learn_model_from_name(name);
    } catch (const std::invalid_argument& e) {
      in.refuse(std::string("learn_model: ") + e.what());
    }
  }
  if (j.contains("refine_budget")) {
    r.refine_budget = in.integer(j["refine_budget"], "refine_budget", 1, kMaxOracleBudget);
  }
  if (j.contains("surrogate_budget")) {
    r.surrogate_budget =
        in.integer(j["surrogate_budget"], "surrogate_budget", 1, kMaxSurrogateBudget);
  }
  // The grid of `flextune schedule` (tune --study tunes the task alone): checked here, read
  // by the schedule from the study's source.
  if (j.contains("schedule")) {
    try {
      (void)parse_schedule_grid(j["schedule"], "schedule");
    } catch (const std::invalid_argument& e) {
      in.refuse(e.what());
    }
  }
  if (j.contains("sweep_points")) {
    r.sweep_points = in.integer(j["sweep_points"], "sweep_points", 2, 10000);
    const double grid = std::pow(double(r.sweep_points), double(r.gains.size()));
    if (grid > double(kMaxSweepEvaluations)) {
      in.refuse("sweep_points = " + std::to_string(r.sweep_points) + " for " +
                std::to_string(r.gains.size()) + " tuned gains is " + number_text(grid) +
                " oracle runs: at most " + std::to_string(kMaxSweepEvaluations));
    }
  }

  if (j.contains("uncertain")) {
    read_uncertain(in, j["uncertain"], r, study.uncertainty);
  } else {
    for (const char* key : {"robust", "uncertainty_sampling"}) {
      if (j.contains(key)) {
        in.refuse(std::string(key) + " needs 'uncertain' (the set to be robust over)");
      }
    }
  }
  if (j.contains("uncertainty_sampling")) {
    read_sampling(in, j["uncertainty_sampling"], study.uncertainty);
  }
  if (j.contains("robust")) {
    try {
      study.robust = parse_robust_measure(in.text(j["robust"], "robust"));
    } catch (const std::invalid_argument& e) {
      in.refuse(e.what());
    }
  }
  if (!study.uncertainty.empty()) {
    if (r.strategy == Strategy::learn) {
      // As RobustRequest::validate() refuses it, so that study --check does too.
      in.refuse(
          "uncertain: strategy 'learn' tunes one plant; robust tuning over an uncertainty set "
          "takes surrogate-then-oracle, surrogate, oracle or sweep");
    }
    try {
      study.uncertainty.validate();
    } catch (const std::invalid_argument& e) {
      in.refuse(e.what());
    }
    if (uses_surrogate(r.strategy)) {
      for (const UncertainParameter& p : study.uncertainty.parameters) {
        if (p.name != "payload_kg") {
          in.refuse("uncertain." + p.name + ": the network has no input for " + p.name +
                    ", so the '" + std::string(strategy_name(r.strategy)) +
                    "' strategy cannot tune over it: give \"strategy\": \"oracle\" or "
                    "\"sweep\"");
        }
      }
    }
  }

  // The gains before tuning: a tuned one starts at its default, moved into its bounds.
  study.untuned_gains = r.task.gains;
  for (std::size_t i = 0; i < r.gains.size(); ++i) {
    const double start = std::clamp(get_gain(r.task.gains, r.gains[i]), r.lower[i], r.upper[i]);
    set_gain(study.untuned_gains, r.gains[i], start);
    set_gain(r.task.gains, r.gains[i], start);
  }
  // Every rule above is checked with the study's key names; the request's own check, in
  // its field names, is the backstop for a rule this reader does not know.
  try {
    r.validate();
  } catch (const std::invalid_argument& e) {
    in.refuse(e.what());
  }
  return study;
}

Study load_study(const std::filesystem::path& path) {
  return parse_study(io::read_json_file(path), path.string());
}

std::string study_template() {
  // Written by hand rather than dumped: the keys in the order a reader meets them. The
  // default gains (Kp 600, Kd 400, Kvc 0) violate two of the requirements (settling 2.62 s,
  // peak |u| 251 V), and the criterion alone would pick a slow joint (Kp 300, Kd 400 settles
  // in 5.9 s): the settling-time requirement decides the answer. The oracle strategy runs
  // in about a second (the automatic budget: 40 runs per tuned gain); the surrogate strategies
  // build a network for the study first.
  return R"({
  "task": {"theta_ref_deg": 24, "payload_kg": 0.5},
  "gains": {
    "kp": {"min": 300, "max": 800},
    "kd": {"min": 100, "max": 400},
    "kvc": {"min": 0, "max": 1e6}
  },
  "objective": {"criterion": 1.0},
  "requirements": {"settling_time_s": 2.5, "overshoot_percent": 2.0, "peak_abs_command_V": 250},
  "u_max_V": 300,
  "plant": {"L": 0.7, "EI": 6.3, "rho": 0.324, "Jh": 2.0, "bv": 3.0, "ku": 0.035, "Jt": 0,
            "zeta": 0.005},
  "modes": 2,
  "law": "mpid",
  "t_final_s": 10,
  "strategy": "oracle"
}
)";
}

std::string study_key_reference() {
  return R"(A study file is one JSON object; every key is optional, and any other key is refused.

task           {"theta_ref_deg": step reference in degrees, non-zero (default 24),
                "payload_kg": tip payload Mt in kg, >= 0 (default 0.5)}
gains          {"kp" | "kd" | "kvc": a number (fixed) or {"min": ..., "max": ...} (tuned,
                min < max)}; Kp in V/rad, Kd in V s/rad, Kvc in V s/m^2; |value| <= 1e6,
                1e5, 1e9. A gain left out is fixed at Kp 600, Kd 400, Kvc 0; at least one
                must be tuned. Without "gains": Kvc tuned in [0, 1e6].
objective      {metric: weight in [1e-100, 1e100]}: minimises the weighted sum (default {"criterion": 1}).
requirements   {metric: upper bound >= 0}: each must hold on the simulator (default none).
               Metrics: criterion, integral_delta_sq, integral_t_delta_sq, ise_error,
               itae_error, settling_time_s, overshoot_percent, rise_time_s,
               peak_abs_command_V, final_error_deg, peak_tip_deflection_m.
u_max_V        actuator limit |u| <= u_max in V, > 0 (default none).
plant          {symbol: value} for L, EI, rho, Jh, bv, ku, Jt, zeta, N (as a --plant file;
               the payload is task.payload_kg).
modes          retained flexible modes N, 1..5 (default 2; or plant.N, not both).
law            "mpid" (default), "mpid-relay" or "pd".
t_final_s      horizon of every simulator run in s, in [0.001, 700] (default 10).
strategy       "surrogate-then-oracle" (default), "surrogate", "oracle", "sweep" or
               "learn" (the learning loop: no surrogate built beforehand).
optimizer      "direct-l", "crs2", "mlsl", "isres", "bobyqa", "cobyla", "lbfgs", "ceres",
               "grid" or "brent" (one tuned gain only) (default: the strategy's measured
               choice; not with "sweep").
oracle_budget  simulator runs of the oracle strategy and of the fallback to it, the cap
               of learn's, 1..1000 (learn: 2..400) (default automatic: 16 for one
               gain without requirements (learn: 30), else 40 per tuned gain).
learn_batch    learn: points per iteration, run together, 1..64 (default 1).
learn_seed     learn: seed of the initial design and the committee (default 1).
learn_model    learn: "committee" (anchored networks, default) or "kriging" (a
               Gaussian process), the model fitted to the runs.
refine_budget  simulator runs refining the network's proposal (surrogate-then-oracle),
               1..1000 (default automatic: 6 for one gain without requirements, else 24).
surrogate_budget  network evaluations of the global search (surrogate strategies),
               1..100000 (default automatic: 200 for one gain without requirements,
               else 2000).
sweep_points   grid points per tuned gain (strategy sweep or optimizer grid), 2..10000,
               at most 100000 runs in all (default 40).
uncertain      robust tuning over a set: {name: {"min": ..., "max": ...} or
               {"plus_minus": fraction of the nominal, in (0, 1)}} for payload_kg and the
               plant symbols L, EI, rho, Jh, bv, ku, Jt, zeta. The surrogate strategies take
               payload_kg only (the network's input); plant symbols need strategy oracle or
               sweep. Every requirement and settling must hold at every point of the set.
robust         the measure over the set's objectives J_i: "worst-case" (default), "mean",
               "mean+<k>std" (e.g. "mean+2std"), "cvar:<alpha>" (mean of the worst
               ceil((1 - alpha) M) values, 0 < alpha < 1).
uncertainty_sampling  {"method": "grid" (default; ends included), "lhs" or "sobol",
               "samples": M in 1..1000 (default 10 per parameter), "corners": add the 2^d
               corners (default false), "seed": of lhs and sobol (default 1)}.
schedule       {"theta_ref_deg": "start:stop:step", "payload_kg": "start:stop:step"}: the
               grid of flextune schedule (stop included, step > 0, at most 2500 points;
               --grid is refused beside it). tune --study ignores it and tunes the task.
)";
}

std::string describe_study(const Study& study) {
  const TuneRequest& r = study.request;
  std::ostringstream out;
  out << "task: theta_ref " << number_text(util::rad_to_deg(r.task.theta_ref_rad)) << " deg, Mt "
      << number_text(r.task.payload_mass_kg) << " kg\n";
  out << "tuned:";
  for (std::size_t i = 0; i < r.gains.size(); ++i) {
    out << " " << r.gains[i] << " [" << number_text(r.lower[i]) << ", " << number_text(r.upper[i])
        << "]";
  }
  out << "\nfixed:";
  if (r.gains.size() == kGainNames.size()) out << " none";
  for (const std::string& name : kGainNames) {
    if (std::find(r.gains.begin(), r.gains.end(), name) != r.gains.end()) continue;
    out << " " << name << " " << number_text(get_gain(r.task.gains, name));
  }
  out << "\nobjective:";
  for (std::size_t i = 0; i < r.objective.size(); ++i) {
    out << (i ? " +" : "") << " " << number_text(r.objective[i].weight) << " * "
        << sim::metric_name(r.objective[i].metric);
  }
  out << "\nrequirements:";
  if (r.requirements.empty()) out << " none";
  for (std::size_t i = 0; i < r.requirements.size(); ++i) {
    const Requirement& q = r.requirements[i];
    out << (i ? "; " : " ") << q.metric << " <= " << number_text(q.upper_bound) << " "
        << sim::metric_unit(*sim::find_metric(q.metric));
  }
  out << "\nu_max: "
      << (std::isfinite(r.u_max_V) ? number_text(r.u_max_V) + " V" : std::string("none"))
      << ", law " << r.law << ", t_final " << number_text(r.t_final_s) << " s, N = " << r.arm.modes
      << " modes\n";
  const nlohmann::json defaults = io::plant_json(plant::ArmParams{});
  const nlohmann::json plant = io::plant_json(r.arm);
  std::string changed;
  for (const auto& [key, value] : plant.items()) {
    if (key != "Mt" && key != "N" && value != defaults[key]) {
      changed += (changed.empty() ? "" : ", ") + key + " " + number_text(value.get<double>());
    }
  }
  out << "plant: " << (changed.empty() ? std::string("the default arm") : changed) << "\n";
  out << "strategy: " << strategy_name(r.strategy);
  if (r.optimizer) out << ", optimizer " << optimizer_name(*r.optimizer);
  const Budgets b = resolve_budgets(r);
  switch (r.strategy) {
    case Strategy::oracle:
      out << ", oracle budget " << b.oracle_budget << " (polish " << b.oracle_polish_budget << ")";
      break;
    case Strategy::surrogate_then_oracle:
      out << ", surrogate budget " << b.surrogate_budget << ", refine budget " << b.refine_budget
          << ", oracle budget " << b.oracle_budget << " (fallback)";
      break;
    case Strategy::surrogate:
      out << ", surrogate budget " << b.surrogate_budget;
      break;
    case Strategy::sweep:
      out << ", " << r.sweep_points << " points per gain";
      break;
    case Strategy::learn:
      out << ", oracle budget " << b.oracle_budget << ", batch " << r.learn_batch << ", model "
          << learn_model_name(r.learn_model) << ", seed " << r.learn_seed;
      break;
  }
  out << "\n";
  if (!study.uncertainty.empty()) {
    const UncertaintySet& u = study.uncertainty;
    out << "robust: " << study.robust.name() << " over";
    for (const UncertainParameter& p : u.parameters) {
      out << " " << p.name << " [" << number_text(p.lower) << ", " << number_text(p.upper) << "]";
    }
    out << "; " << sample_points(with_automatic_samples(u, study.robust)).size() << " samples ("
        << sampling_name(u.sampling) << (u.corners ? ", corners" : "")
        << "); requirements and settling at every sample\n";
  }
  // Whether `tune --study` without --model can build the network it needs (a refusal here
  // is not the study's: a model of one's own may cover it).
  if (uses_surrogate(r.strategy)) {
    try {
      const DefaultSurrogateOptions o = default_surrogate_options(r, study.uncertainty);
      out << "default surrogate (without --model): outputs criterion";
      for (const std::string& name : o.outputs) out << ", " << name;
      out << "; domain";
      for (const data::Variable& v : o.domain.variables) {
        out << " " << v.name << " [" << number_text(v.lower) << ", " << number_text(v.upper) << "]";
      }
      out << "\n";
    } catch (const std::invalid_argument& e) {
      out << "default surrogate (without --model): not available: " << e.what() << "\n";
    }
  }
  return out.str();
}

namespace {

std::string gains_label(const control::Gains& g) {
  char text[96];
  std::snprintf(text, sizeof text, "Kp %.4g, Kd %.4g, Kvc %.4g", g.kp_V_per_rad, g.kd_V_s_per_rad,
                g.kvc_V_s_per_m2);
  return text;
}

}  // namespace

void plot_study_response(const Study& study, const TuneSummary& summary,
                         const std::filesystem::path& output) {
  const TuneRequest& r = study.request;
  plant::ArmParams arm = r.arm;
  arm.payload_mass_kg = r.task.payload_mass_kg;
  const plant::ArmModel model = plant::build_arm(arm);
  sim::SimulationOptions options = r.simulation_options();
  options.sample_interval_s = 1e-3;
  control::Gains tuned = r.task.gains;
  for (std::size_t i = 0; i < summary.gain_names.size() && i < summary.gains.size(); ++i) {
    set_gain(tuned, summary.gain_names[i], summary.gains[i]);
  }
  std::vector<sim::LabelledRun> runs;
  const auto run = [&](const std::string& label, const control::Gains& gains) {
    runs.push_back({label + ": " + gains_label(gains), gains.kvc_V_s_per_m2,
                    sim::simulate(model, *control::make_law(r.law, gains), options)});
  };
  run(summary.feasible ? "tuned" : "tuned (not feasible)", tuned);
  run("untuned", study.untuned_gains);

  sim::ResponseBounds bounds;
  bounds.u_max_V = r.u_max_V;
  for (const Requirement& q : r.requirements) {
    if (q.metric == "settling_time_s") bounds.settling_time_s = q.upper_bound;
    if (q.metric == "overshoot_percent") bounds.overshoot_percent = q.upper_bound;
    if (q.metric == "peak_abs_command_V") bounds.peak_abs_command_V = q.upper_bound;
  }
  const std::string title = r.law + " tuned to requirements (" +
                            std::string(strategy_name(r.strategy)) + "): theta_ref " +
                            number_text(util::rad_to_deg(r.task.theta_ref_rad)) + " deg, Mt " +
                            number_text(r.task.payload_mass_kg) + " kg";
  sim::plot_responses(runs, r.task.theta_ref_rad, bounds, output, title);
}

DefaultSurrogateOptions default_surrogate_options(const TuneRequest& request,
                                                  const UncertaintySet& uncertainty) {
  DefaultSurrogateOptions o = default_surrogate_options(request);
  for (const UncertainParameter& p : uncertainty.parameters) {
    if (p.name != "payload_kg") continue;
    data::Variable& v = o.domain.variables[o.domain.index("payload_kg")];
    v.lower = std::min(v.lower, p.lower);
    v.upper = std::max(v.upper, p.upper);
  }
  return o;
}

DefaultSurrogateOptions default_surrogate_options(const TuneRequest& request) {
  if (request.custom_oracle != nullptr) {
    throw std::invalid_argument(
        "the default surrogate models the built-in simulator, not a custom oracle");
  }
  DefaultSurrogateOptions o;
  o.arm = request.arm;
  o.arm.payload_mass_kg = request.task.payload_mass_kg;
  o.law = request.law;
  o.t_final_s = request.t_final_s;
  o.max_abs_command_V = request.u_max_V;
  // The network predicts the criterion always; beside it, every other metric the objective
  // or a requirement names, in sim::all_metrics() order, so that studies naming the same
  // metrics share one model whatever their roles or order.
  for (const sim::Metric m : sim::all_metrics()) {
    if (m == sim::Metric::criterion) continue;
    const std::string name(sim::metric_name(m));
    bool needed = false;
    for (const ObjectiveTerm& t : request.objective) needed = needed || t.metric == m;
    for (const Requirement& q : request.requirements) needed = needed || q.metric == name;
    if (needed) o.outputs.push_back(name);
  }
  // Each variable's range: the default's, widened to hold what the request needs there.
  auto widen = [&](const std::string& name, double lo, double hi) {
    data::Variable& v = o.domain.variables[o.domain.index(name)];
    v.lower = std::min(v.lower, lo);
    v.upper = std::max(v.upper, hi);
  };
  const double theta_deg = util::rad_to_deg(request.task.theta_ref_rad);
  widen("theta_ref_deg", theta_deg, theta_deg);
  widen("payload_kg", request.task.payload_mass_kg, request.task.payload_mass_kg);
  for (const std::string& name : kGainNames) {
    const auto it = std::find(request.gains.begin(), request.gains.end(), name);
    if (it == request.gains.end()) {
      const double value = get_gain(request.task.gains, name);
      widen(name, value, value);
    } else {
      const auto i = static_cast<std::size_t>(it - request.gains.begin());
      widen(name, request.lower[i], request.upper[i]);
    }
  }
  if (!(theta_deg > 0)) {
    throw std::invalid_argument(
        "theta_ref_deg = " + number_text(theta_deg) +
        ": the default surrogate models steps with theta_ref > 0 only (its input is log "
        "theta_ref); use the oracle strategy, or a model of your own");
  }
  // Above ~1e7 no step of the default arm settles (tune.hpp's gain caps): a data set
  // reaching there is mostly unstable runs, and the network fails to fit after all the work.
  const double kvc_upper = o.domain.variables[o.domain.index("kvc")].upper;
  if (kvc_upper > kMaxDefaultSurrogateKvc_V_s_per_m2) {
    throw std::invalid_argument(
        "kvc = " + number_text(kvc_upper) +
        ": the default surrogate covers Kvc <= " + number_text(kMaxDefaultSurrogateKvc_V_s_per_m2) +
        " (beyond it no run of the arm settles); narrow the bounds, use the oracle strategy, "
        "or a model of your own");
  }
  const double kvc_lower = o.domain.variables[o.domain.index("kvc")].lower;
  if (!(kvc_lower + kSurrogateKvcLogOffset > 0)) {
    throw std::invalid_argument(
        "kvc = " + number_text(kvc_lower) + ": the default surrogate models Kvc > " +
        number_text(-kSurrogateKvcLogOffset) +
        " only (its input is log(Kvc + 2e4)); use the oracle strategy, or a model of your own");
  }
  return o;
}

}  // namespace flextune::tune
