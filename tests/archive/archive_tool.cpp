// A helper of the archive's multi-process tests (driven by the .cmake scripts here): writes
// records in one process, checks them in another, so that "read back" means read from the
// file by a process that did not write it.
//   archive_tool write PATH N SEED   N records, one add() each (keys from SEED)
//   archive_tool check PATH N SEED   each of them found, its result bit for bit; a key one
//                                    bit away in a gain or a plant parameter is not found
//   archive_tool count PATH N        the archive holds exactly N records, none corrupt
#include "check.hpp"

#include <flextune/archive/archive.hpp>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

using namespace flextune;

namespace {

archive::RunKey key_of(long seed, long i) {
  archive::RunKey k;
  k.gains.kvc_V_s_per_m2 = 1e5 * static_cast<double>(seed) + 1.0 / 3.0 * static_cast<double>(i);
  k.arm.payload_mass_kg = 0.25 + 1e-3 * static_cast<double>(i % 250);
  return k;
}

sim::SimulationResult result_of(long seed, long i) {
  sim::SimulationResult r;
  r.stable = i % 7 != 0;
  r.settled = i % 5 != 0;
  r.reason = r.stable ? "completed" : "diverged: |delta| > L/2 at t = 1.5 s";
  r.t_end_s = 10;
  r.criteria.criterion = 1e-4 * (1.0 + static_cast<double>(seed)) / (1.0 + static_cast<double>(i));
  r.criteria.settling_time_s = i % 5 != 0 ? 2.5 : INFINITY;
  r.rhs_evaluations = 1000 + i;
  return r;
}

double flip_last_bit(double v) {
  std::uint64_t bits = 0;
  std::memcpy(&bits, &v, sizeof bits);
  bits ^= 1;
  std::memcpy(&v, &bits, sizeof v);
  return v;
}

bool same_bits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: archive_tool write|check|count PATH N [SEED]\n");
    return 2;
  }
  const std::string mode = argv[1];
  archive::ArchiveOptions options;
  options.path = argv[2];
  const long n = std::atol(argv[3]);
  const long seed = argc > 4 ? std::atol(argv[4]) : 0;
  if (mode == "write") {
    archive::Archive a(options);
    for (long i = 0; i < n; ++i) a.add(key_of(seed, i), result_of(seed, i));
    return 0;
  }
  options.read_only = true;
  const archive::Archive a(options);
  if (mode == "count") {
    std::printf("%ld records, %ld corrupt\n", a.size(), a.corrupt_records());
    CHECK(a.size() == n);
    CHECK(a.corrupt_records() == 0);
    CHECK(a.torn_tail_bytes() == 0);
    return flextune_test::report();
  }
  for (long i = 0; i < n; ++i) {
    const auto got = a.find(key_of(seed, i));
    CHECK(got.has_value());
    if (!got) continue;
    const sim::SimulationResult want = result_of(seed, i);
    CHECK(got->stable == want.stable && got->settled == want.settled);
    CHECK(got->reason == want.reason);
    CHECK(same_bits(got->criteria.criterion, want.criteria.criterion));
    CHECK(same_bits(got->criteria.settling_time_s, want.criteria.settling_time_s));
    CHECK(std::isnan(got->criteria.overshoot_percent));  // not observed: NaN kept
    CHECK(got->rhs_evaluations == want.rhs_evaluations);
    archive::RunKey gain = key_of(seed, i);
    gain.gains.kvc_V_s_per_m2 = flip_last_bit(gain.gains.kvc_V_s_per_m2);
    CHECK(!a.find(gain).has_value());
    archive::RunKey plant = key_of(seed, i);
    plant.arm.flexural_rigidity_N_m2 = flip_last_bit(plant.arm.flexural_rigidity_N_m2);
    CHECK(!a.find(plant).has_value());
  }
  std::printf("%ld of %ld records checked in %s\n", n, a.size(), argv[2]);
  return flextune_test::report();
}
