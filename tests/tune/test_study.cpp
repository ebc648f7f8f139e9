// The study file: hand-written JSON text read into the request fields it means, the
// defaults where a key is absent, and every class of refusal with the key, value and rule
// named.
#include <flextune/data/domain.hpp>
#include <flextune/io/atomic_file.hpp>
#include <flextune/tune/study.hpp>

#include "check.hpp"

#include <cmath>
#include <filesystem>
#include <limits>
#include <string>

#include <unistd.h>

using namespace flextune;
using flextune::tune::parse_study;
using flextune::tune::Study;

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

Study parse(const std::string& text) {
  return parse_study(nlohmann::json::parse(text), "s.json");
}

// The message of a refusal, or "<accepted>".
std::string refusal(const nlohmann::json& j) {
  try {
    (void)parse_study(j, "s.json");
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "<accepted>";
}

// Passes when parsing `text` is refused with a message that starts with the source and
// contains `expected`.
void check_refused(const std::string& text, const std::string& expected, int line) {
  const std::string got = refusal(nlohmann::json::parse(text));
  const bool ok = got.rfind("s.json: ", 0) == 0 && got.find(expected) != std::string::npos;
  ::flextune_test::record(ok, __FILE__, line,
                          text + " refused with '" + expected + "', got '" + got + "'");
}
#define CHECK_REFUSED(text, expected) check_refused(text, expected, __LINE__)

void test_defaults() {
  const Study s = parse("{}");
  const tune::TuneRequest& r = s.request;
  CHECK_NEAR(r.task.theta_ref_rad, 24 * kDeg, 1e-15, 0);
  CHECK(r.task.payload_mass_kg == 0.5);
  CHECK(r.arm.payload_mass_kg == 0.5);
  CHECK(r.task.gains.kp_V_per_rad == 600 && r.task.gains.kd_V_s_per_rad == 400);
  CHECK((r.gains == std::vector<std::string>{"kvc"}));
  CHECK((r.lower == std::vector<double>{0}) && (r.upper == std::vector<double>{1e6}));
  CHECK(r.objective.size() == 1 && r.objective[0].metric == sim::Metric::criterion &&
        r.objective[0].weight == 1.0);
  CHECK(r.requirements.empty());
  CHECK(std::isinf(r.u_max_V));
  CHECK(r.law == "mpid" && r.t_final_s == 10.0 && r.arm.modes == 2);
  CHECK(r.arm.flexural_rigidity_N_m2 == plant::ArmParams{}.flexural_rigidity_N_m2);
  CHECK(r.strategy == tune::Strategy::surrogate_then_oracle && !r.optimizer);
  const tune::TuneRequest defaults;
  CHECK(r.oracle_budget == defaults.oracle_budget && r.refine_budget == defaults.refine_budget &&
        r.surrogate_budget == defaults.surrogate_budget &&
        r.sweep_points == defaults.sweep_points &&
        r.oracle_polish_budget == defaults.oracle_polish_budget);
  CHECK(r.model == nullptr && r.custom_oracle == nullptr);
  CHECK(s.untuned_gains.kvc_V_s_per_m2 == 0 && s.untuned_gains.kp_V_per_rad == 600);
  CHECK(s.source_name == "s.json" && s.source == nlohmann::json::object());
}

// The robust keys (DESIGN §8, §10): ranges, fractions, measures, sampling; each refusal.
void test_robust_keys() {
  const Study design = parse(R"({"task": {"theta_ref_deg": 20, "payload_kg": 0.4},
    "uncertain": {"payload_kg": {"min": 0.25, "max": 0.5}}, "robust": "worst-case"})");
  CHECK(design.uncertainty.parameters.size() == 1);
  CHECK(design.uncertainty.parameters[0].name == "payload_kg");
  CHECK(design.uncertainty.parameters[0].lower == 0.25 &&
        design.uncertainty.parameters[0].upper == 0.5);
  CHECK(design.robust.measure == tune::RobustMeasure::worst_case);
  CHECK(design.uncertainty.sampling == tune::Sampling::grid && design.uncertainty.samples == 0);
  // Without "robust" the measure is the worst case; plus_minus is a fraction of the
  // nominal (EI 6.3 ± 20 %, the payload the task's 0.4 ± 10 %).
  const Study fraction = parse(R"({"task": {"payload_kg": 0.4}, "strategy": "oracle",
    "uncertain": {"EI": {"plus_minus": 0.2}, "payload_kg": {"plus_minus": 0.1}},
    "uncertainty_sampling": {"method": "lhs", "samples": 7, "corners": true, "seed": 5}})");
  const auto& p = fraction.uncertainty.parameters;
  CHECK(p.size() == 2 && p[0].name == "EI" && p[1].name == "payload_kg");
  CHECK_NEAR(p[0].lower, 6.3 * 0.8, 1e-15, 0);
  CHECK_NEAR(p[0].upper, 6.3 * 1.2, 1e-15, 0);
  CHECK_NEAR(p[1].lower, 0.36, 1e-15, 0);
  CHECK_NEAR(p[1].upper, 0.44, 1e-15, 0);
  CHECK(fraction.robust.measure == tune::RobustMeasure::worst_case);
  CHECK(fraction.uncertainty.sampling == tune::Sampling::lhs);
  CHECK(fraction.uncertainty.samples == 7 && fraction.uncertainty.corners);
  CHECK(fraction.uncertainty.seed == 5);
  const Study cvar = parse(R"({"uncertain": {"payload_kg": {"min": 0.3, "max": 0.5}},
    "robust": "cvar:0.75"})");
  CHECK(cvar.robust.measure == tune::RobustMeasure::cvar && cvar.robust.alpha == 0.75);
  const Study spread = parse(R"({"uncertain": {"payload_kg": {"min": 0.3, "max": 0.5}},
    "robust": "mean+1.5std"})");
  CHECK(spread.robust.measure == tune::RobustMeasure::mean_plus_k_std && spread.robust.k == 1.5);

  CHECK_REFUSED(R"({"robust": "worst-case"})",
                "robust needs 'uncertain' (the set to be robust over)");
  CHECK_REFUSED(R"({"uncertain": {}})", "uncertain is empty");
  CHECK_REFUSED(R"({"uncertain": {"Mt": {"min": 0.2, "max": 0.3}}})",
                "uncertain: unknown parameter 'Mt' (expected payload_kg, L, EI");
  CHECK_REFUSED(R"({"uncertain": {"payload_kg": {"min": 0.5, "max": 0.25}}})",
                "uncertain.payload_kg: min 0.5 must be below max 0.25");
  CHECK_REFUSED(R"({"uncertain": {"payload_kg": {"min": 0.25}}})",
                "uncertain.payload_kg: missing 'max'");
  CHECK_REFUSED(R"({"uncertain": {"payload_kg": {"min": -0.1, "max": 0.3}}})",
                "uncertain.payload_kg = -0.1: ");
  CHECK_REFUSED(R"({"strategy": "oracle", "uncertain": {"EI": {"plus_minus": 1.5}}})",
                "uncertain.EI.plus_minus = 1.5: a fraction of the nominal value in (0, 1)");
  CHECK_REFUSED(R"({"strategy": "oracle", "uncertain": {"bv": {"plus_minus": 0.1}},
    "plant": {"bv": 0}})",
                "uncertain.bv.plus_minus: the nominal value is 0");
  CHECK_REFUSED(R"({"uncertain": {"payload_kg": {"min": 0.3, "max": 0.4, "plus_minus": 0.1}}})",
                "uncertain.payload_kg: give min and max, or plus_minus, not both");
  CHECK_REFUSED(R"({"uncertain": {"EI": {"min": 5, "max": 7}}})",
                "uncertain.EI: the network has no input for EI, so the 'surrogate-then-oracle' "
                "strategy cannot tune over it");
  CHECK_REFUSED(R"({"uncertain": {"payload_kg": {"min": 0.3, "max": 0.4}}, "robust": "cvar:1.2"})",
                "robust 'cvar:1.2': alpha must be in (0, 1)");
  CHECK_REFUSED(R"({"uncertain": {"payload_kg": {"min": 0.3, "max": 0.4}}, "robust": "mean+std"})",
                "robust 'mean+std' is not a robust measure");
  CHECK_REFUSED(R"({"uncertain": {"payload_kg": {"min": 0.3, "max": 0.4}}, "robust": "max"})",
                "(accepted: worst-case, mean, mean+<k>std");
  CHECK_REFUSED(R"({"uncertain": {"payload_kg": {"min": 0.3, "max": 0.4}},
    "uncertainty_sampling": {"method": "halton"}})",
                "uncertainty_sampling.method: sampling 'halton' is not one of grid, lhs, sobol");
  CHECK_REFUSED(R"({"uncertain": {"payload_kg": {"min": 0.3, "max": 0.4}},
    "uncertainty_sampling": {"samples": 0}})",
                "uncertainty_sampling.samples must be an integer in 1..1000, not 0");
  CHECK_REFUSED(R"({"uncertain": {"payload_kg": {"min": 0.3, "max": 0.4}},
    "uncertainty_sampling": {"corners": "yes"}})",
                "uncertainty_sampling.corners must be true or false");
  CHECK_REFUSED(R"({"uncertainty_sampling": {"samples": 5}})",
                "uncertainty_sampling needs 'uncertain'");
  // A grid of 3 parameters at 1000 samples is 10^3 points; at 1001, 11^3 = 1331: refused.
  CHECK(refusal(nlohmann::json::parse(R"({"strategy": "oracle", "uncertain": {
    "payload_kg": {"min": 0.3, "max": 0.4}, "EI": {"plus_minus": 0.1},
    "rho": {"plus_minus": 0.1}}, "uncertainty_sampling": {"samples": 1000, "corners": true}})")) ==
        "<accepted>");
  CHECK_REFUSED(R"({"strategy": "oracle", "uncertain": {"payload_kg": {"min": 0.3, "max": 0.4},
    "EI": {"plus_minus": 0.1}, "rho": {"plus_minus": 0.1}, "Jh": {"plus_minus": 0.1}},
    "uncertainty_sampling": {"samples": 1000}})",
                "the set has more than 1000 points");
}

// DESIGN §8's example, less the robust keys (test_robust_keys has them).
void test_design_example() {
  const Study s = parse(R"({
    "task":  {"theta_ref_deg": 20, "payload_kg": 0.4},
    "gains": {"kp": {"min": 300, "max": 800}, "kd": {"min": 100, "max": 400},
              "kvc": {"min": 0, "max": 1e6}},
    "objective": {"criterion": 1.0},
    "requirements": {"settling_time_s": 2.5, "overshoot_percent": 2.0,
                     "peak_abs_command_V": 250},
    "u_max_V": 300,
    "plant": {"EI": 6.3}, "law": "mpid", "t_final_s": 10, "modes": 2,
    "strategy": "surrogate-then-oracle"
  })");
  const tune::TuneRequest& r = s.request;
  CHECK_NEAR(r.task.theta_ref_rad, 20 * kDeg, 1e-15, 0);
  CHECK(r.task.payload_mass_kg == 0.4 && r.arm.payload_mass_kg == 0.4);
  CHECK((r.gains == std::vector<std::string>{"kp", "kd", "kvc"}));
  CHECK((r.lower == std::vector<double>{300, 100, 0}));
  CHECK((r.upper == std::vector<double>{800, 400, 1e6}));
  // Requirements in the object's order (nlohmann sorts keys).
  CHECK(r.requirements.size() == 3);
  CHECK(r.requirements[0].metric == "overshoot_percent" && r.requirements[0].upper_bound == 2.0);
  CHECK(r.requirements[1].metric == "peak_abs_command_V" && r.requirements[1].upper_bound == 250);
  CHECK(r.requirements[2].metric == "settling_time_s" && r.requirements[2].upper_bound == 2.5);
  CHECK(r.u_max_V == 300);
  CHECK(r.strategy == tune::Strategy::surrogate_then_oracle);
  // Tuned gains start at their defaults: all three lie inside their bounds.
  CHECK(s.untuned_gains.kp_V_per_rad == 600 && s.untuned_gains.kd_V_s_per_rad == 400 &&
        s.untuned_gains.kvc_V_s_per_m2 == 0);
}

void test_fixed_and_tuned_gains() {
  // A number fixes a gain; a gain left out keeps its default; tuned gains in kp, kd, kvc order.
  Study s = parse(R"({"gains": {"kvc": {"min": 1e3, "max": 1e5}, "kp": {"min": 700, "max": 900},
                                "kd": 250}})");
  CHECK((s.request.gains == std::vector<std::string>{"kp", "kvc"}));
  CHECK((s.request.lower == std::vector<double>{700, 1e3}));
  CHECK(s.request.task.gains.kd_V_s_per_rad == 250);
  // The untuned starting point moves into the bounds: Kp 600 → 700, Kvc 0 → 1e3.
  CHECK(s.untuned_gains.kp_V_per_rad == 700 && s.untuned_gains.kvc_V_s_per_m2 == 1e3);
  CHECK(s.untuned_gains.kd_V_s_per_rad == 250);

  s = parse(R"({"gains": {"kd": {"min": 50, "max": 300}}})");
  CHECK((s.request.gains == std::vector<std::string>{"kd"}));
  CHECK(s.request.task.gains.kp_V_per_rad == 600 && s.request.task.gains.kvc_V_s_per_m2 == 0);
}

void test_objective_plant_and_budgets() {
  Study s = parse(R"({"objective": {"criterion": 1, "settling_time_s": 1e-3},
                      "plant": {"EI": 5.5, "zeta": 0.01}, "modes": 3, "law": "pd",
                      "gains": {"kd": {"min": 100, "max": 400}}, "t_final_s": 6, "strategy": "oracle", "oracle_budget": 9})");
  const tune::TuneRequest& r = s.request;
  CHECK(r.objective.size() == 2);
  CHECK(r.objective[0].metric == sim::Metric::criterion && r.objective[0].weight == 1);
  CHECK(r.objective[1].metric == sim::Metric::settling_time_s && r.objective[1].weight == 1e-3);
  CHECK(r.arm.flexural_rigidity_N_m2 == 5.5 && r.arm.modal_damping_ratio == 0.01);
  CHECK(r.arm.modes == 3 && r.law == "pd" && r.t_final_s == 6);
  CHECK(r.strategy == tune::Strategy::oracle && r.oracle_budget == 9);
  // The polish stays automatic: three eighths of a budget below the one-gain default.
  CHECK(r.oracle_polish_budget == -1 && tune::resolve_budgets(r).oracle_polish_budget == 3);

  s = parse(R"({"plant": {"N": 4}, "strategy": "surrogate-then-oracle", "refine_budget": 3,
                "surrogate_budget": 500, "optimizer": "cobyla"})");
  CHECK(s.request.arm.modes == 4 && s.request.refine_budget == 3);
  CHECK(s.request.surrogate_budget == 500 && s.request.optimizer == tune::Optimizer::cobyla);

  s = parse(R"({"strategy": "sweep", "sweep_points": 12})");
  CHECK(s.request.strategy == tune::Strategy::sweep && s.request.sweep_points == 12);

  // An integer written as a number with an exponent or a fraction of zero is that integer,
  // in the plant's N as in the study's own keys.
  s = parse(R"({"strategy": "oracle", "oracle_budget": 1e2, "modes": 3.0})");
  CHECK(s.request.oracle_budget == 100 && s.request.arm.modes == 3);
  CHECK(parse(R"({"plant": {"N": 4e0}})").request.arm.modes == 4);

  // The default step is the one a file of 24 deg gives, to the last bit (it was one ulp
  // apart: another archive key and another answer for "the same" study).
  CHECK(parse("{}").request.task.theta_ref_rad ==
        parse(R"({"task": {"theta_ref_deg": 24}})").request.task.theta_ref_rad);
}

void test_template_loads() {
  const Study s = parse_study(nlohmann::json::parse(tune::study_template()), "template");
  CHECK((s.request.gains == std::vector<std::string>{"kp", "kd", "kvc"}));
  CHECK(s.request.requirements.size() == 3);
  CHECK(s.request.u_max_V == 300 && s.request.strategy == tune::Strategy::oracle);
  // Every top-level key the template shows is a study key, and it shows each one that
  // needs no particular strategy.
  const nlohmann::json j = nlohmann::json::parse(tune::study_template());
  for (const char* key : {"task", "gains", "objective", "requirements", "u_max_V", "plant", "modes",
                          "law", "t_final_s", "strategy"}) {
    CHECK(j.contains(key));
  }
  const std::string reference = tune::study_key_reference();
  for (const std::string& key : tune::study_keys()) CHECK(reference.find(key) != std::string::npos);
  const std::string described = tune::describe_study(s);
  CHECK(described.find("tuned: kp [300, 800] kd [100, 400] kvc [0, 1000000]\nfixed: none\n") !=
        std::string::npos);
  CHECK(described.find("requirements: overshoot_percent <= 2 %; peak_abs_command_V <= 250 V; "
                       "settling_time_s <= 2.5 s\n") != std::string::npos);
  // The learn strategy's line names every key that sets its path, the seed too.
  const std::string learn = tune::describe_study(
      parse(R"({"strategy": "learn", "learn_batch": 2, "learn_seed": 5, "oracle_budget": 20})"));
  CHECK(learn.find("strategy: learn, oracle budget 20, batch 2, model committee, seed 5\n") !=
        std::string::npos);
}

void test_load_study() {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("flextune_test_study_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  const auto file = dir / "s.json";
  io::write_file_atomically(file, R"({"task": {"theta_ref_deg": 10}})");
  const Study s = tune::load_study(file);
  CHECK_NEAR(s.request.task.theta_ref_rad, 10 * kDeg, 1e-15, 0);
  CHECK(s.source_name == file.string());
  io::write_file_atomically(file, R"({"task": {"theta_ref_deg": 0}})");
  CHECK_THROWS_WITH(tune::load_study(file), file.string() + ": task.theta_ref_deg = 0");
  io::write_file_atomically(file, R"({"task": )");
  CHECK_THROWS_WITH(tune::load_study(file), "malformed JSON");
  // A file that is not there is bad input (exit 2 on the command line).
  CHECK_THROWS_WITH(tune::load_study(dir / "missing.json"), "missing.json: no such file");
  std::filesystem::remove_all(dir);
}

void test_refusals() {
  // The file's shape.
  CHECK_REFUSED("[1, 2]", "a study must be a JSON object, not [1,2]");
  CHECK_REFUSED(R"({"gians": {}})", "unknown key 'gians' (study keys: task, gains, objective");
  CHECK_REFUSED(R"({"task": {"theta_ref": 20}})",
                "task: unknown key 'theta_ref' (expected theta_ref_deg, payload_kg)");
  CHECK_REFUSED(R"({"gains": {"ki": 3}})", "gains: unknown key 'ki' (expected kp, kd, kvc)");
  CHECK_REFUSED(R"({"gains": {"kp": {"min": 1, "max": 2, "start": 1}}})",
                "gains.kp: unknown key 'start' (expected min, max)");
  CHECK_REFUSED(R"({"gains": {"kvc": {"min": 0}}})",
                "gains.kvc: missing 'max' (a tuned gain needs both min and max)");
  // Unknown metrics, with the list of known ones.
  CHECK_REFUSED(R"({"requirements": {"settle_time": 2}})",
                "requirements: unknown metric 'settle_time' (metrics: criterion, "
                "integral_delta_sq, integral_t_delta_sq, ise_error, itae_error, settling_time_s");
  CHECK_REFUSED(R"({"objective": {"energy": 1}})", "objective: unknown metric 'energy'");
  // Bounds.
  CHECK_REFUSED(R"({"gains": {"kvc": {"min": 1e6, "max": 1e3}}})",
                "gains.kvc: min 1000000 must be below max 1000");
  CHECK_REFUSED(R"({"gains": {"kp": {"min": 500, "max": 500}}})",
                "gains.kp: min 500 must be below max 500");
  CHECK_REFUSED(R"({"requirements": {"overshoot_percent": -1}})",
                "requirements.overshoot_percent = -1: an upper bound must be >= 0");
  // Weights.
  CHECK_REFUSED(R"({"objective": {"criterion": 0}})",
                "objective.criterion = 0: a weight must be > 0");
  CHECK_REFUSED(R"({"objective": {"criterion": -2}})", "objective.criterion = -2");
  // A weight that makes every J overflow (or vanish) would leave the search flat.
  CHECK_REFUSED(R"({"objective": {"settling_time_s": 1e308}})",
                "objective.settling_time_s = 1e+308: a weight must be > 0, within [1e-100, 1e100]");
  CHECK_REFUSED(R"({"objective": {"criterion": 5e-324}})", "within [1e-100, 1e100]");
  CHECK_REFUSED(R"({"objective": {}})", "objective is empty");
  // No tuned gain.
  CHECK_REFUSED(R"({"gains": {"kp": 600, "kvc": 2e5}})", "gains: no tuned gain");
  CHECK_REFUSED(R"({"gains": {}})", "gains: no tuned gain");
  // Caps, tuned and fixed.
  CHECK_REFUSED(R"({"gains": {"kvc": {"min": 0, "max": 1e12}}})",
                "gains.kvc.max = 1e+12: |value| must be <= 1000000000");
  CHECK_REFUSED(R"({"gains": {"kd": 1e7}})", "gains.kd = 10000000: |value| must be <= 100000");
  CHECK_REFUSED(R"({"gains": {"kp": {"min": -2e6, "max": 800}}})", "gains.kp.min = -2000000");
  // The task.
  CHECK_REFUSED(R"({"task": {"theta_ref_deg": 0}})", "task.theta_ref_deg = 0: must be non-zero");
  CHECK_REFUSED(R"({"task": {"payload_kg": -0.1}})", "task.payload_kg = -0.1: must be >= 0");
  // Wrong JSON types, the value quoted.
  CHECK_REFUSED(R"({"task": {"payload_kg": "heavy"}})",
                R"(task.payload_kg must be a number, not "heavy")");
  CHECK_REFUSED(R"({"task": 24})", "task must be a JSON object, not 24");
  CHECK_REFUSED(
      R"({"gains": {"kp": "600"}})",
      R"(gains.kp must be a number (fixed) or {"min": ..., "max": ...} (tuned), not "600")");
  CHECK_REFUSED(R"({"gains": {"kp": {"min": true, "max": 800}}})",
                "gains.kp.min must be a number, not true");
  CHECK_REFUSED(R"({"strategy": 3})", "strategy must be a string, not 3");
  CHECK_REFUSED(R"({"modes": 2.5})", "modes must be an integer in 1..5, not 2.5");
  CHECK_REFUSED(R"({"modes": 6.0})", "modes must be an integer in 1..5, not 6.0");
  CHECK_REFUSED(R"({"modes": -0.5})", "modes must be an integer in 1..5, not -0.5");
  CHECK_REFUSED(R"({"modes": 9})", "modes must be an integer in 1..5, not 9");
  CHECK_REFUSED(R"({"requirements": ["settling_time_s"]})",
                R"(requirements must be a JSON object, not ["settling_time_s"])");
  CHECK_REFUSED(R"({"requirements": {"settling_time_s": null}})",
                "requirements.settling_time_s must be a number, not null");
  CHECK_REFUSED(R"({"plant": {"EI": "stiff"}})", R"('EI' must be a number, not "stiff")");
  CHECK_REFUSED(R"({"u_max_V": 0})", "u_max_V = 0: must be > 0");
  // Names.
  CHECK_REFUSED(R"({"strategy": "magic"})",
                "strategy 'magic' is not one of surrogate, surrogate-then-oracle, oracle, sweep");
  CHECK_REFUSED(R"({"optimizer": "newton"})", "optimizer 'newton' is not one of direct-l");
  CHECK_REFUSED(R"({"law": "pid"})", "law 'pid' is not one of");
  // The plant: the file reader's rules, the payload is the task's, one number of modes.
  CHECK_REFUSED(R"({"plant": {"length": 1}})", "unknown plant parameter 'length'");
  CHECK_REFUSED(R"({"plant": {"Mt": 1}})", "plant: 'Mt' is not a plant key in a study");
  CHECK_REFUSED(R"({"plant": {"EI": -1}})",
                "plant: invalid arm parameter EI (flexural rigidity, N m^2) = -1");
  CHECK_REFUSED(R"({"plant": {"N": 3}, "modes": 2})", "modes and plant.N both");
  CHECK_REFUSED(R"({"plant": {"N": 2.5}})", "'N' must be an integer, not 2.5");
  CHECK_REFUSED(R"({"t_final_s": 800})", "t_final_s = 800: must be in [0.001, 700] s");
  // Shorter than one interval of the metrics' grid: refused by the reader, not at the first
  // simulator run.
  CHECK_REFUSED(R"({"t_final_s": 0.0001})", "t_final_s = 0.0001: must be in [0.001, 700] s");
  // A step the integrator resolves, and at most a turn (1e308 deg is not "inf rad").
  CHECK_REFUSED(R"({"task": {"theta_ref_deg": 1e-300}})",
                "task.theta_ref_deg = 1e-300: |theta_ref_deg| must be in [0.001, 360]");
  CHECK_REFUSED(R"({"task": {"theta_ref_deg": 1e308}})",
                "task.theta_ref_deg = 1e+308: |theta_ref_deg| must be in [0.001, 360]");
  // Keys the strategy would ignore, and budgets out of range.
  CHECK_REFUSED(R"({"strategy": "oracle", "refine_budget": 3})",
                "refine_budget applies to strategy surrogate-then-oracle only (the strategy is "
                "'oracle')");
  CHECK_REFUSED(R"({"strategy": "surrogate", "oracle_budget": 3})", "oracle_budget applies to");
  CHECK_REFUSED(R"({"strategy": "oracle", "surrogate_budget": 30})", "surrogate_budget applies");
  CHECK_REFUSED(R"({"sweep_points": 30})", "sweep_points applies to strategy sweep");
  CHECK_REFUSED(R"({"strategy": "sweep", "optimizer": "bobyqa"})",
                "the sweep strategy evaluates a grid");
  CHECK_REFUSED(R"({"strategy": "oracle", "oracle_budget": 0})",
                "oracle_budget must be an integer in 1..1000, not 0");
  CHECK_REFUSED(R"({"strategy": "oracle", "oracle_budget": 1e20})",
                "oracle_budget must be an integer in 1..1000, not 1e+20");
  CHECK_REFUSED(R"({"strategy": "oracle", "oracle_budget": 18446744073709551615})",
                "oracle_budget must be an integer in 1..1000");
  CHECK_REFUSED(R"({"strategy": "sweep", "sweep_points": 100,
                    "gains": {"kp": {"min": 300, "max": 800}, "kd": {"min": 100, "max": 400},
                              "kvc": {"min": 0, "max": 1e6}}})",
                "sweep_points = 100 for 3 tuned gains is 1000000 oracle runs: at most 100000");

  // Refused when read (so by study --check too), not only when tune() runs them.
  CHECK_REFUSED(R"({"strategy": "learn", "oracle_budget": 1})",
                "oracle_budget = 1: the learn strategy needs at least 2 runs");
  CHECK_REFUSED(R"({"strategy": "learn", "oracle_budget": 401})",
                "oracle_budget = 401: the learn strategy runs at most 400 (it refits its models");
  CHECK(parse(R"({"strategy": "learn", "oracle_budget": 400})").request.oracle_budget == 400);
  CHECK_REFUSED(R"({"strategy": "learn", "uncertain": {"payload_kg": {"plus_minus": 0.1}}})",
                "uncertain: strategy 'learn' tunes one plant");
  CHECK_REFUSED(R"({"strategy": "oracle", "learn_model": "kriging"})",
                "learn_model applies to strategy learn");
  CHECK_REFUSED(R"({"strategy": "learn", "learn_model": "gp"})",
                "learn_model: unknown learn model 'gp' (expected committee, kriging)");
  CHECK_REFUSED(R"({"strategy": "learn", "learn_model": 1})", "learn_model must be a string");
  CHECK(parse(R"({"strategy": "learn", "learn_model": "kriging"})").request.learn_model ==
        tune::LearnModel::kriging);
  CHECK(parse(R"({"strategy": "learn"})").request.learn_model == tune::LearnModel::committee);
  CHECK_REFUSED(R"({"strategy": "gradient"})",
                "strategy 'gradient' is not one of surrogate, surrogate-then-oracle, oracle, "
                "sweep, learn");
  CHECK_THROWS_WITH(tune::parse_strategy("gradient"),
                    "(expected surrogate, surrogate-then-oracle, oracle, sweep, learn)");
  CHECK_REFUSED(R"({"strategy": "oracle", "optimizer": "brent",
                    "gains": {"kp": {"min": 300, "max": 800}, "kvc": {"min": 0, "max": 1e6}}})",
                "optimizer 'brent' minimises over one variable, not 2 tuned gains");

  // Non-finite numbers cannot be written in JSON text, but a program can build them.
  nlohmann::json j = nlohmann::json::object();
  j["u_max_V"] = std::numeric_limits<double>::quiet_NaN();
  CHECK(refusal(j) == "s.json: u_max_V = nan must be finite");
  j = {{"gains", {{"kvc", {{"min", 0.0}, {"max", std::numeric_limits<double>::infinity()}}}}}};
  CHECK(refusal(j) == "s.json: gains.kvc.max = inf must be finite");
  j = {{"requirements", {{"settling_time_s", -std::numeric_limits<double>::infinity()}}}};
  CHECK(refusal(j) == "s.json: requirements.settling_time_s = -inf must be finite");
}

void test_default_surrogate_options() {
  const data::Domain base = data::Domain::arm_default();
  // Inside the default domain: the default domain, so the model is shared.
  tune::DefaultSurrogateOptions o = tune::default_surrogate_options(parse("{}").request);
  CHECK(o.domain == base);
  // Widened to hold the task, the tuned bounds and the fixed gains.
  o = tune::default_surrogate_options(parse(R"({"task": {"theta_ref_deg": 40, "payload_kg": 0.1},
                "gains": {"kp": 1000, "kvc": {"min": 1e3, "max": 3e6}},
                "plant": {"EI": 5}})")
                                          .request);
  const auto range = [&](const std::string& name) {
    const data::Variable& v = o.domain.variables[o.domain.index(name)];
    return std::pair{v.lower, v.upper};
  };
  CHECK((range("theta_ref_deg") == std::pair{5.0, 40.0}));
  CHECK((range("payload_kg") == std::pair{0.1, 0.5}));
  CHECK((range("kp") == std::pair{300.0, 1000.0}));
  CHECK((range("kd") == std::pair{100.0, 400.0}));
  CHECK((range("kvc") == std::pair{0.0, 3e6}));
  CHECK(o.arm.flexural_rigidity_N_m2 == 5);
  CHECK(o.outputs.empty() && o.law == "mpid" && o.t_final_s == 10 &&
        std::isinf(o.max_abs_command_V));
  // The oracle's setting, and an output for each metric named beyond the criterion, in the
  // metrics' own order whatever the study's.
  o = tune::default_surrogate_options(parse(R"({"objective": {"criterion": 1, "itae_error": 0.1},
                "requirements": {"peak_abs_command_V": 240, "settling_time_s": 2,
                                 "criterion": 1e-3},
                "law": "pd", "gains": {"kd": {"min": 100, "max": 400}}, "t_final_s": 6,
                "u_max_V": 200})")
                                          .request);
  CHECK((o.outputs ==
         std::vector<std::string>{"itae_error", "settling_time_s", "peak_abs_command_V"}));
  CHECK(o.law == "pd" && o.t_final_s == 6 && o.max_abs_command_V == 200);
  // Where the network's logarithmic inputs are undefined.
  CHECK_THROWS_WITH(
      tune::default_surrogate_options(parse(R"({"task": {"theta_ref_deg": -10}})").request),
      "theta_ref > 0 only");
  CHECK_THROWS_WITH(tune::default_surrogate_options(
                        parse(R"({"gains": {"kvc": {"min": -1e5, "max": 1e5}}})").request),
                    "kvc = -100000");
}

// The plot of a study: the tuned gains (from the summary) beside the untuned ones, each
// bound the study sets drawn and labelled, none it does not set.
void test_plot() {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    ("flextune_test_study_plot_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  Study s = parse(R"({"gains": {"kp": {"min": 300, "max": 800}, "kvc": {"min": 0, "max": 1e6}},
                      "requirements": {"settling_time_s": 2.5, "peak_abs_command_V": 240},
                      "u_max_V": 300, "strategy": "oracle"})");
  tune::TuneSummary summary;
  summary.gain_names = {"kp", "kvc"};
  summary.gains = {500, 1e5};
  summary.feasible = true;
  tune::plot_study_response(s, summary, dir / "p.svg");
  const std::string svg = io::read_file(dir / "p.svg");
  for (const char* text : {">tuned: Kp 500, Kd 400, Kvc 1e+05<", ">untuned: Kp 600, Kd 400, Kvc 0<",
                           ">settling-time bound 2.5 s<", ">peak |u| bound 240 V<", ">u_max 300 V<",
                           "settling band<", ">command u (V)<"}) {
    ::flextune_test::record(svg.find(text) != std::string::npos, __FILE__, __LINE__,
                            std::string("plot has the text ") + text);
  }
  CHECK(svg.find("overshoot bound") == std::string::npos);  // no overshoot requirement
  std::filesystem::remove_all(dir);
}

}  // namespace

int main() {
  test_defaults();
  test_design_example();
  test_fixed_and_tuned_gains();
  test_objective_plant_and_budgets();
  test_template_loads();
  test_load_study();
  test_refusals();
  test_robust_keys();
  test_default_surrogate_options();
  test_plot();
  return flextune_test::report();
}
