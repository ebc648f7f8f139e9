#include <flextune/archive/bytes.hpp>
#include <flextune/archive/run_result.hpp>

#include <cstdio>
#include <iterator>
#include <stdexcept>

namespace flextune::archive {

namespace {

#if defined(__GLIBCXX__) && defined(__x86_64__)
// A field added to Criteria must be archived too (a result read back must be the run's).
static_assert(sizeof(sim::Criteria) == 13 * sizeof(double),
              "Criteria changed: update result_bytes()");
#endif

// RES2 added Criteria::settling_bound_excess (last of the criteria); a RES1 result, from a
// run that had no settling bound to measure it for, reads back with it NaN, as it was.
constexpr std::uint32_t kResultMagic = 0x32534552;    // "RES2"
constexpr std::uint32_t kResultMagicV1 = 0x31534552;  // "RES1"

// Criteria's fields in one order for the codec and the CSV.
struct Field {
  const char* name;
  double sim::Criteria::*member;
};
constexpr Field kCriteria[] = {
    {"criterion", &sim::Criteria::criterion},
    {"integral_delta_sq", &sim::Criteria::integral_delta_sq},
    {"integral_t_delta_sq", &sim::Criteria::integral_t_delta_sq},
    {"ise_error", &sim::Criteria::ise_error},
    {"itae_error", &sim::Criteria::itae_error},
    {"settling_time_s", &sim::Criteria::settling_time_s},
    {"overshoot_percent", &sim::Criteria::overshoot_percent},
    {"rise_time_s", &sim::Criteria::rise_time_s},
    {"peak_theta_rad", &sim::Criteria::peak_theta_rad},
    {"peak_abs_command_V", &sim::Criteria::peak_abs_command_V},
    {"final_error_rad", &sim::Criteria::final_error_rad},
    {"peak_tip_deflection_m", &sim::Criteria::peak_tip_deflection_m},
    {"settling_bound_excess", &sim::Criteria::settling_bound_excess},
};
constexpr std::size_t kCriteriaV1 = 12;  // RES1 had the first 12

std::string g17(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

}  // namespace

std::string result_bytes(const sim::SimulationResult& r) {
  ByteWriter w;
  w.u32(kResultMagic);
  w.u8(r.stable ? 1 : 0);
  w.u8(r.settled ? 1 : 0);
  w.text(r.reason);
  w.f64(r.t_end_s);
  for (const Field& f : kCriteria) w.f64(r.criteria.*f.member);
  w.i64(r.rhs_evaluations);
  w.i64(r.steps);
  w.f64(r.wall_time_s);
  return std::move(w.bytes());
}

sim::SimulationResult result_from_bytes(std::string_view bytes) {
  ByteReader in(bytes);
  const std::uint32_t magic = in.u32();
  if (magic != kResultMagic && magic != kResultMagicV1)
    throw std::runtime_error("not a run result");
  sim::SimulationResult r;
  r.stable = in.u8() != 0;
  r.settled = in.u8() != 0;
  r.reason = in.text();
  r.t_end_s = in.f64();
  const std::size_t fields = magic == kResultMagic ? std::size(kCriteria) : kCriteriaV1;
  for (std::size_t i = 0; i < fields; ++i) r.criteria.*kCriteria[i].member = in.f64();
  r.rhs_evaluations = static_cast<long>(in.i64());
  r.steps = static_cast<long>(in.i64());
  r.wall_time_s = in.f64();
  if (!in.at_end()) throw std::runtime_error("run result: bytes after its last field");
  return r;
}

std::vector<std::pair<std::string, std::string>> result_columns(const sim::SimulationResult& r) {
  std::vector<std::pair<std::string, std::string>> c = {
      {"stable", r.stable ? "1" : "0"},
      {"settled", r.settled ? "1" : "0"},
      {"reason", r.reason},
      {"t_end_s", g17(r.t_end_s)},
  };
  for (const Field& f : kCriteria) c.emplace_back(f.name, g17(r.criteria.*f.member));
  c.emplace_back("rhs_evaluations", std::to_string(r.rhs_evaluations));
  c.emplace_back("steps", std::to_string(r.steps));
  c.emplace_back("wall_time_s", g17(r.wall_time_s));
  return c;
}

}  // namespace flextune::archive
