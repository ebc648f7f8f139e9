#include <flextune/archive/bytes.hpp>
#include <flextune/archive/run_key.hpp>
#include <flextune/util/number_text.hpp>
#include <flextune/util/ode.hpp>

#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

namespace flextune::archive {

namespace {

// A field added to one of these structs changes what determines a run; the key must
// then encode it (below) or two different runs would share a record. These sizes
// make such a change fail to compile here instead of silently sharing records (the
// layout checked is libstdc++ on x86-64, the project's platform).
#if defined(__GLIBCXX__) && defined(__x86_64__)
static_assert(sizeof(plant::ArmParams) == 80, "ArmParams changed: update RunKey::bytes()");
static_assert(sizeof(control::Gains) == 24, "Gains changed: update RunKey::bytes()");
static_assert(sizeof(sim::IntegratorSettings) == 64,
              "IntegratorSettings changed: update RunKey::bytes()");
// SimulationOptions::wall_time_limit_s is not in the key: a run that completes is the same
// run under any limit, and one the limit stopped is never archived (Archive::add_all).
static_assert(sizeof(sim::SimulationOptions) == 200,
              "SimulationOptions changed: update RunKey::bytes()");
#endif

// The settling bound as far as it determines the run: only with the metrics observed.
double effective_settling_bound(const sim::SimulationOptions& o) {
  return o.time_domain_metrics ? o.settling_bound_s : std::numeric_limits<double>::quiet_NaN();
}

// Leads every key, so that bytes of another kind (or a later layout) never decode as one.
constexpr std::uint32_t kKeyMagic = 0x3159454B;  // "KEY1"

void doubles(ByteWriter& w, const std::vector<double>& v) {
  w.u32(static_cast<std::uint32_t>(v.size()));
  for (double x : v) w.f64(x);
}

std::vector<double> doubles(ByteReader& r) {
  const std::uint32_t n = r.u32();
  if (n > 64) throw std::runtime_error("key: initial state of " + std::to_string(n) + " values");
  std::vector<double> v(n);
  for (double& x : v) x = r.f64();
  return v;
}

std::string g17(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string joined_doubles(const std::vector<double>& v) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (i > 0) s += ' ';
    s += g17(v[i]);
  }
  return s;
}

}  // namespace

std::string RunKey::bytes() const {
  if (!archivable()) {
    throw std::invalid_argument("archive: a run that records a trajectory (sample_interval_s = " +
                                g17(options.sample_interval_s) + ") is not archived");
  }
  ByteWriter w;
  w.u32(kKeyMagic);
  w.u32(oracle_revision);
  w.f64(arm.link_length_m);
  w.f64(arm.flexural_rigidity_N_m2);
  w.f64(arm.mass_per_length_kg_m);
  w.f64(arm.hub_inertia_kg_m2);
  w.f64(arm.hub_damping_N_m_s);
  w.f64(arm.torque_gain_N_m_per_V);
  w.f64(arm.payload_mass_kg);
  w.f64(arm.payload_inertia_kg_m2);
  w.f64(arm.modal_damping_ratio);
  w.i64(arm.modes);
  w.text(law);
  w.f64(gains.kp_V_per_rad);
  w.f64(gains.kd_V_s_per_rad);
  w.f64(gains.kvc_V_s_per_m2);
  const sim::SimulationOptions& o = options;
  w.f64(o.theta_ref_rad);
  w.f64(o.t_final_s);
  w.f64(o.max_abs_error_rad);
  w.f64(o.max_abs_deflection_fraction_of_length);
  w.f64(o.max_abs_command_V);
  w.u8(o.secondary_criteria ? 1 : 0);
  w.u8(o.time_domain_metrics ? 1 : 0);
  w.f64(o.metrics_interval_s);
  w.f64(o.settling_band_fraction);
  doubles(w, o.initial_positions);
  doubles(w, o.initial_rates);
  w.text(ode::method_name(o.integrator.method));
  w.text(o.integrator.erk_table);
  w.f64(o.integrator.relative_tolerance);
  w.f64(o.integrator.absolute_tolerance);
  w.i64(o.integrator.max_steps);
  // Last and only where it changes the run's result: every key without one is the bytes it
  // was before the bound existed, so older archives' records stay found.
  if (const double bound = effective_settling_bound(o); !std::isnan(bound)) w.f64(bound);
  return std::move(w.bytes());
}

RunKey RunKey::from_bytes(std::string_view bytes) {
  ByteReader r(bytes);
  if (r.u32() != kKeyMagic) throw std::runtime_error("not a run key");
  RunKey k;
  k.oracle_revision = r.u32();
  k.arm.link_length_m = r.f64();
  k.arm.flexural_rigidity_N_m2 = r.f64();
  k.arm.mass_per_length_kg_m = r.f64();
  k.arm.hub_inertia_kg_m2 = r.f64();
  k.arm.hub_damping_N_m_s = r.f64();
  k.arm.torque_gain_N_m_per_V = r.f64();
  k.arm.payload_mass_kg = r.f64();
  k.arm.payload_inertia_kg_m2 = r.f64();
  k.arm.modal_damping_ratio = r.f64();
  k.arm.modes = static_cast<int>(r.i64());
  k.law = r.text();
  k.gains.kp_V_per_rad = r.f64();
  k.gains.kd_V_s_per_rad = r.f64();
  k.gains.kvc_V_s_per_m2 = r.f64();
  sim::SimulationOptions& o = k.options;
  o.theta_ref_rad = r.f64();
  o.t_final_s = r.f64();
  o.max_abs_error_rad = r.f64();
  o.max_abs_deflection_fraction_of_length = r.f64();
  o.max_abs_command_V = r.f64();
  o.sample_interval_s = 0;
  o.secondary_criteria = r.u8() != 0;
  o.time_domain_metrics = r.u8() != 0;
  o.metrics_interval_s = r.f64();
  o.settling_band_fraction = r.f64();
  o.initial_positions = doubles(r);
  o.initial_rates = doubles(r);
  o.integrator.method = ode::parse_method(r.text());
  o.integrator.erk_table = r.text();
  o.integrator.relative_tolerance = r.f64();
  o.integrator.absolute_tolerance = r.f64();
  o.integrator.max_steps = r.i64();
  if (!r.at_end()) o.settling_bound_s = r.f64();
  if (!r.at_end()) throw std::runtime_error("run key: bytes after its last field");
  return k;
}

std::vector<std::pair<std::string, std::string>> key_columns(const RunKey& k) {
  const sim::SimulationOptions& o = k.options;
  return {
      {"oracle_revision", std::to_string(k.oracle_revision)},
      {"L", g17(k.arm.link_length_m)},
      {"EI", g17(k.arm.flexural_rigidity_N_m2)},
      {"rho", g17(k.arm.mass_per_length_kg_m)},
      {"Jh", g17(k.arm.hub_inertia_kg_m2)},
      {"bv", g17(k.arm.hub_damping_N_m_s)},
      {"ku", g17(k.arm.torque_gain_N_m_per_V)},
      {"payload_kg", g17(k.arm.payload_mass_kg)},
      {"Jt", g17(k.arm.payload_inertia_kg_m2)},
      {"zeta", g17(k.arm.modal_damping_ratio)},
      {"N", std::to_string(k.arm.modes)},
      {"law", k.law},
      {"kp", g17(k.gains.kp_V_per_rad)},
      {"kd", g17(k.gains.kd_V_s_per_rad)},
      {"kvc", g17(k.gains.kvc_V_s_per_m2)},
      {"theta_ref_rad", g17(o.theta_ref_rad)},
      {"t_final_s", g17(o.t_final_s)},
      {"max_abs_error_rad", g17(o.max_abs_error_rad)},
      {"max_abs_deflection_fraction", g17(o.max_abs_deflection_fraction_of_length)},
      {"u_max_V", g17(o.max_abs_command_V)},
      {"secondary_criteria", o.secondary_criteria ? "1" : "0"},
      {"time_domain_metrics", o.time_domain_metrics ? "1" : "0"},
      {"metrics_interval_s", g17(o.metrics_interval_s)},
      {"settling_band_fraction", g17(o.settling_band_fraction)},
      {"settling_bound_s", g17(effective_settling_bound(o))},
      {"initial_positions", joined_doubles(o.initial_positions)},
      {"initial_rates", joined_doubles(o.initial_rates)},
      {"integrator", ode::method_name(o.integrator.method)},
      {"erk_table", o.integrator.erk_table},
      {"rtol", g17(o.integrator.relative_tolerance)},
      {"atol", g17(o.integrator.absolute_tolerance)},
      {"max_steps", std::to_string(o.integrator.max_steps)},
  };
}

std::string plant_text(const plant::ArmParams& a) {
  // Exact values: the listing groups records by this text, and two plants a digit apart
  // are two plants.
  using util::exact_number_text;
  return "L " + exact_number_text(a.link_length_m) + ", EI " +
         exact_number_text(a.flexural_rigidity_N_m2) + ", rho " +
         exact_number_text(a.mass_per_length_kg_m) + ", Jh " +
         exact_number_text(a.hub_inertia_kg_m2) + ", bv " + exact_number_text(a.hub_damping_N_m_s) +
         ", ku " + exact_number_text(a.torque_gain_N_m_per_V) + ", Jt " +
         exact_number_text(a.payload_inertia_kg_m2) + ", zeta " +
         exact_number_text(a.modal_damping_ratio) + ", N " + std::to_string(a.modes);
}

}  // namespace flextune::archive
