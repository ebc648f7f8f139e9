// The archive in one process: the key's exactness, damage (a torn tail, a corrupt record)
// skipped and the rest used, the cap, clear, refusals; ArchivedObjective against the
// oracle it wraps. (Across processes: archive_round_trip.cmake, archive_concurrent.cmake.)
#include "check.hpp"

#include <flextune/archive/archive.hpp>
#include <flextune/archive/report.hpp>
#include <flextune/archive/run_result.hpp>
#include <flextune/tune/archived_objective.hpp>
#include <flextune/util/fnv1a.hpp>

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

using namespace flextune;
namespace fs = std::filesystem;

namespace {

fs::path fresh(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("flextune_test_archive_" + name + "_" +
                                                  std::to_string(::getpid()) + ".ftarc");
  fs::remove(p);
  fs::remove(p.string() + ".lock");
  return p;
}

// The archive and the lock file that stays beside it.
void remove_archive(const fs::path& p) {
  fs::remove(p);
  fs::remove(p.string() + ".lock");
}

archive::ArchiveOptions at(const fs::path& p, std::uint64_t cap = archive::kDefaultMaxBytes) {
  archive::ArchiveOptions o;
  o.path = p;
  o.max_bytes = cap;
  return o;
}

archive::RunKey key(int i) {
  archive::RunKey k;
  k.gains.kvc_V_s_per_m2 = 1000.0 * i + 0.1;
  return k;
}

sim::SimulationResult result(int i) {
  sim::SimulationResult r;
  r.stable = r.settled = true;
  r.reason = "completed";
  r.criteria.criterion = 1e-4 + 1e-7 * i;
  return r;
}

double next_up(double v) {
  return std::nextafter(v, INFINITY);
}

std::string read_all(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

void write_all(const fs::path& p, const std::string& s) {
  std::ofstream(p, std::ios::binary | std::ios::trunc) << s;
}

void test_key_is_exact() {
  const archive::RunKey base = key(1);
  CHECK(archive::RunKey::from_bytes(base.bytes()).bytes() == base.bytes());
  // One last bit anywhere is another run.
  auto differs = [&](auto change) {
    archive::RunKey k = base;
    change(k);
    return k.bytes() != base.bytes();
  };
  CHECK(differs([](archive::RunKey& k) { k.gains.kp_V_per_rad = next_up(k.gains.kp_V_per_rad); }));
  CHECK(differs(
      [](archive::RunKey& k) { k.gains.kvc_V_s_per_m2 = next_up(k.gains.kvc_V_s_per_m2); }));
  CHECK(differs(
      [](archive::RunKey& k) { k.arm.hub_inertia_kg_m2 = next_up(k.arm.hub_inertia_kg_m2); }));
  CHECK(
      differs([](archive::RunKey& k) { k.arm.payload_mass_kg = next_up(k.arm.payload_mass_kg); }));
  CHECK(differs([](archive::RunKey& k) { k.arm.modes = 3; }));
  CHECK(differs([](archive::RunKey& k) { k.law = "pd"; }));
  CHECK(differs(
      [](archive::RunKey& k) { k.options.theta_ref_rad = next_up(k.options.theta_ref_rad); }));
  CHECK(differs([](archive::RunKey& k) { k.options.t_final_s = 5; }));
  CHECK(differs([](archive::RunKey& k) { k.options.max_abs_command_V = 300; }));
  CHECK(differs([](archive::RunKey& k) { k.options.time_domain_metrics = true; }));
  CHECK(differs(
      [](archive::RunKey& k) { k.options.secondary_criteria = !k.options.secondary_criteria; }));
  CHECK(differs([](archive::RunKey& k) { k.options.integrator.method = ode::Method::arkode_erk; }));
  CHECK(differs([](archive::RunKey& k) { k.options.integrator.relative_tolerance = 1e-6; }));
  CHECK(differs([](archive::RunKey& k) { k.options.initial_positions = {0.1, 0, 0}; }));
  CHECK(differs([](archive::RunKey& k) { k.oracle_revision += 1; }));
  // The listing's plant label names values exactly: a digit apart is another plant.
  archive::RunKey near = base;
  near.arm.flexural_rigidity_N_m2 = 6.3000001;
  archive::RunKey at = base;
  at.arm.flexural_rigidity_N_m2 = 6.3;
  CHECK(archive::plant_text(near.arm) != archive::plant_text(at.arm));
  CHECK(archive::plant_text(at.arm).find("EI 6.3,") != std::string::npos);
  archive::RunKey plus = base, minus = base;
  plus.gains.kvc_V_s_per_m2 = 0.0;
  minus.gains.kvc_V_s_per_m2 = -0.0;
  CHECK(plus.bytes() != minus.bytes());  // bit patterns, not values
  archive::RunKey traj = base;
  traj.options.sample_interval_s = 1e-3;
  CHECK(!traj.archivable());
  CHECK_THROWS(traj.bytes(), std::invalid_argument);
}

// Little-endian bytes as the archive's layout (docs/archive.md) writes them, by hand.
std::string le_bytes(std::uint64_t v, int n) {
  std::string s;
  for (int i = 0; i < n; ++i) s.push_back(static_cast<char>(v >> (8 * i)));
  return s;
}
std::string le_double(double v) {
  std::uint64_t bits = 0;
  std::memcpy(&bits, &v, sizeof bits);
  return le_bytes(bits, 8);
}

// A settling bound is in the key only where it changes the run (the metrics observed),
// appended last: a key without one is the bytes it was before bounds existed.
void test_key_settling_bound() {
  archive::RunKey metrics = key(2);
  metrics.options.time_domain_metrics = true;
  archive::RunKey bounded = metrics;
  bounded.options.settling_bound_s = 2.5;
  CHECK(bounded.bytes() == metrics.bytes() + le_double(2.5));
  CHECK(archive::RunKey::from_bytes(bounded.bytes()).options.settling_bound_s == 2.5);
  CHECK(std::isnan(archive::RunKey::from_bytes(metrics.bytes()).options.settling_bound_s));
  archive::RunKey next = bounded;
  next.options.settling_bound_s = next_up(2.5);
  CHECK(next.bytes() != bounded.bytes());
  // Without the metrics the bound measures nothing: the same run, the same key.
  archive::RunKey plain = key(2), plain_bounded = key(2);
  plain_bounded.options.settling_bound_s = 2.5;
  CHECK(plain_bounded.bytes() == plain.bytes());
}

// A result as the first layout (RES1, before settling_bound_excess) wrote it reads back
// with the excess NaN, everything else as written; the current layout keeps the excess.
void test_result_layouts() {
  std::string v1 = le_bytes(0x31534552, 4);  // "RES1"
  v1 += le_bytes(1, 1) + le_bytes(1, 1);     // stable, settled
  v1 += le_bytes(9, 4) + "completed";
  v1 += le_double(10.0);  // t_end_s
  for (int i = 0; i < 12; ++i) v1 += le_double(i == 0 ? 1.25e-5 : i == 5 ? 2.75 : 0.0);
  v1 += le_bytes(1234, 8) + le_bytes(56, 8) + le_double(0.5);
  const sim::SimulationResult r = archive::result_from_bytes(v1);
  CHECK(r.stable && r.settled && r.reason == "completed" && r.t_end_s == 10.0);
  CHECK(r.criteria.criterion == 1.25e-5 && r.criteria.settling_time_s == 2.75);
  CHECK(r.rhs_evaluations == 1234 && r.steps == 56 && r.wall_time_s == 0.5);
  CHECK(std::isnan(r.criteria.settling_bound_excess));
  sim::SimulationResult with = r;
  with.criteria.settling_bound_excess = -0.375;
  CHECK(archive::result_from_bytes(archive::result_bytes(with)).criteria.settling_bound_excess ==
        -0.375);
  CHECK_THROWS(archive::result_from_bytes(v1 + "x"), std::runtime_error);
}

void test_lookup_and_partial_key() {
  const fs::path p = fresh("lookup");
  {
    archive::Archive a(at(p));
    a.add(key(1), result(1));
    archive::RunKey near = key(1);
    near.gains.kvc_V_s_per_m2 = next_up(near.gains.kvc_V_s_per_m2);
    CHECK(!a.find(near).has_value());
    archive::RunKey other_plant = key(1);
    other_plant.arm.flexural_rigidity_N_m2 = next_up(other_plant.arm.flexural_rigidity_N_m2);
    CHECK(!a.find(other_plant).has_value());
    // A prefix of a key is not a key: only complete keys match.
    const std::string bytes = key(1).bytes();
    CHECK(!a.find(std::string_view(bytes).substr(0, bytes.size() - 1)).has_value());
    CHECK(a.find(key(1)).has_value());
    // A run stopped by its wall-clock limit is not kept (it would be served as the run's
    // result to a later study with a longer limit).
    sim::SimulationResult stopped = result(2);
    stopped.failed = true;
    a.add(key(2), stopped);
    CHECK(!a.find(key(2)).has_value());
    // The key does not depend on the limit: a completed run is the same under any.
    archive::RunKey limited = key(1);
    limited.options.wall_time_limit_s = 5;
    CHECK(limited.bytes() == key(1).bytes());
  }
  remove_archive(p);
}

void test_torn_tail_and_corrupt_record() {
  const fs::path p = fresh("damage");
  {
    archive::Archive a(at(p));
    for (int i = 0; i < 5; ++i) a.add(key(i), result(i));
  }
  const std::string whole = read_all(p);
  // A torn last record: the first four are used, the tail ignored and reported.
  write_all(p, whole.substr(0, whole.size() - 7));
  {
    archive::Archive a(at(p));
    CHECK(a.size() == 4);
    CHECK(a.find(key(3)).has_value());
    CHECK(!a.find(key(4)).has_value());
    CHECK(a.torn_tail_bytes() > 0);
    CHECK(a.corrupt_records() == 0);
    // A write after the torn tail: the new record is used, now and after reopening.
    a.add(key(9), result(9));
    CHECK(a.find(key(9)).has_value());
  }
  {
    archive::Archive a(at(p));
    CHECK(a.find(key(9)).has_value());
    CHECK(a.size() == 5);
    CHECK(a.corrupt_records() == 1);  // the torn record, now followed by another
  }
  // A byte flipped inside the third record: skipped and reported, never used; the rest
  // used.
  std::string damaged = whole;
  const std::size_t record = (whole.size() - 16) / 5;  // equal sizes: same shape of key
  damaged[16 + 2 * record + 40] ^= 0x10;
  write_all(p, damaged);
  {
    archive::Archive a(at(p));
    CHECK(a.size() == 4);
    CHECK(a.corrupt_records() == 1);
    CHECK(!a.find(key(2)).has_value());
    CHECK(a.find(key(1)).has_value() && a.find(key(3)).has_value() && a.find(key(4)).has_value());
  }
  // A hostile region: 1 MiB of record magics each claiming 128 KiB, between records. Its
  // resynchronisation would hash 8 GiB (every candidate's claimed length); the scan stops
  // once it has hashed a few times the file's bytes and leaves the rest unread as a torn
  // tail: the records before it used, the region and what follows never misread.
  std::string hostile = whole.substr(0, 16 + 2 * record);
  for (int i = 0; i < 65536; ++i) {
    const unsigned char block[16] = {0x46, 0x54, 0x52, 0x43, 0, 0, 2, 0, 1, 2, 3, 4, 5, 6, 7, 8};
    hostile.append(reinterpret_cast<const char*>(block), sizeof block);
  }
  const std::size_t region_end = hostile.size();
  hostile += whole.substr(16 + 2 * record);
  CHECK(hostile.compare(16 + 2 * record, 4, "FTRC") == 0);  // the record magic, as written
  write_all(p, hostile);
  {
    archive::Archive a(at(p));
    CHECK(a.size() == 2);
    CHECK(a.find(key(0)).has_value() && a.find(key(1)).has_value());
    CHECK(!a.find(key(2)).has_value());  // after the region: not reached
    CHECK(a.torn_tail_bytes() >= hostile.size() - region_end);
  }
  remove_archive(p);
}

// compact(): a damaged file (a corrupt record, a duplicate run, a torn tail) rewritten with
// each valid run once, oldest first: nothing reported any more, every run found before
// found after with its result, the file exactly header + those records.
void test_compact() {
  const fs::path p = fresh("compact");
  {
    archive::Archive a(at(p));
    for (int i = 0; i < 5; ++i) a.add(key(i), result(i));
  }
  const std::string whole = read_all(p);
  const std::size_t record = (whole.size() - 16) / 5;  // equal sizes: same shape of key
  std::string damaged = whole;
  damaged[16 + 1 * record + 40] ^= 0x10;                 // run 1 corrupt
  damaged += whole.substr(16 + 3 * record, record);      // run 3 again
  damaged += whole.substr(16 + 4 * record, record - 9);  // a torn copy of run 4
  write_all(p, damaged);
  {
    archive::Archive a(at(p));
    CHECK(a.size() == 4 && a.corrupt_records() == 1 && a.torn_tail_bytes() == record - 9);
    CHECK(a.duplicate_records() == 1);
    CHECK(archive::summarize(a).to_json()["duplicate_records"] == 1);
    const archive::CompactReport r = a.compact();
    CHECK(r.runs_kept == 4 && r.foreign_kept == 0);
    CHECK(r.duplicates_dropped == 1 && r.damaged_regions_dropped == 1);
    CHECK(r.torn_bytes_dropped == record - 9);
    CHECK(r.bytes_before == damaged.size() && r.bytes_after == 16 + 4 * record);
    CHECK(a.size() == 4 && a.corrupt_records() == 0 && a.torn_tail_bytes() == 0);
  }
  std::string expected = whole.substr(0, 16 + record);  // header, run 0
  expected += whole.substr(16 + 2 * record);            // runs 2, 3, 4
  CHECK(read_all(p) == expected);
  archive::Archive a(at(p));
  CHECK(a.corrupt_records() == 0 && a.torn_tail_bytes() == 0);
  for (int i : {0, 2, 3, 4}) {
    const auto r = a.find(key(i));
    CHECK(r.has_value() && r->criteria.criterion == result(i).criteria.criterion);
  }
  CHECK(!a.find(key(1)).has_value());
  remove_archive(p);
}

void append_u32(std::string& s, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) s.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}

// The record frame as archive.cpp writes it, around any payload (a hand-made record).
std::string frame(const std::string& payload) {
  std::string f;
  append_u32(f, 0x43525446);  // "FTRC"
  append_u32(f, static_cast<std::uint32_t>(payload.size()));
  const std::uint64_t h = util::fnv1a_64(payload);
  append_u32(f, static_cast<std::uint32_t>(h));
  append_u32(f, static_cast<std::uint32_t>(h >> 32));
  return f + payload;
}

// What a compaction cannot read, it does not destroy (hostile review): a region of record
// headers that spends the scan's budget leaves compact() refused and a write beyond the
// cap appended, the file's bytes kept; a record of another version (checksum right, layout
// unknown) kept byte for byte, never used; a file beyond the cap compacted with every run.
void test_compact_keeps_what_it_cannot_read() {
  const fs::path p = fresh("compact_unread");
  {
    archive::Archive a(at(p));
    for (int i = 0; i < 5; ++i) a.add(key(i), result(i));
  }
  const std::string whole = read_all(p);
  const std::size_t record = (whole.size() - 16) / 5;
  // 40 headers, each claiming the rest of the file, then 200 more runs: the 40 claims
  // (each hashed in full) exceed the scan's budget of 8 times the file and 1 MiB, so the
  // scan stops before the runs. The file is beyond the smallest cap, so a write with that
  // cap tries a compaction.
  const fs::path q = fresh("compact_unread_runs");
  {
    archive::Archive b(at(q));
    for (int i = 100; i < 300; ++i) b.add(key(i), result(i));
  }
  const std::string runs = read_all(q).substr(16);
  remove_archive(q);
  std::string hostile = whole;
  for (int k = 40; k > 0; --k) {
    const auto claim = static_cast<std::uint32_t>(16 * (k - 1) + runs.size());
    append_u32(hostile, 0x43525446);  // "FTRC"
    append_u32(hostile, claim);
    append_u32(hostile, 0);  // a checksum that fails
    append_u32(hostile, 0);
  }
  hostile += runs;
  CHECK(hostile.size() > archive::kMinMaxBytes);
  write_all(p, hostile);
  {
    archive::Archive a(at(p));
    CHECK(a.scan_stopped() && a.size() == 5);
    const archive::ArchiveSummary summary = archive::summarize(a);
    CHECK(summary.to_json()["scan_stopped"] == true);
    CHECK(summary.text().find("not read (the scan stopped)") != std::string::npos);
    CHECK_THROWS_WITH(a.compact(), "not compacted, nothing changed");
  }
  CHECK(read_all(p) == hostile);
  {
    archive::Archive a(at(p, archive::kMinMaxBytes));
    a.add(key(9999), result(9999));  // beyond the cap: a compaction, which cannot read it all
    const std::string after = read_all(p);
    CHECK(after.size() > hostile.size() && after.compare(0, hostile.size(), hostile) == 0);
  }
  remove_archive(p);

  // Another version's record between runs 1 and 2: counted, unused, kept by compact().
  const std::string key_bytes = key(7).bytes();
  std::string payload;
  append_u32(payload, static_cast<std::uint32_t>(key_bytes.size()));
  payload += key_bytes + "RES9 a layout of a later flextune";
  const std::string foreign = frame(payload);
  write_all(p, whole.substr(0, 16 + 2 * record) + foreign + whole.substr(16 + 2 * record));
  {
    archive::Archive a(at(p));
    CHECK(a.size() == 5 && a.foreign_records() == 1 && a.corrupt_records() == 0);
    CHECK(!a.find(key(7)).has_value());
    CHECK(archive::summarize(a).to_json()["foreign_records"] == 1);
    const archive::CompactReport r = a.compact();
    CHECK(r.runs_kept == 5 && r.foreign_kept == 1 && r.damaged_regions_dropped == 0);
  }
  CHECK(read_all(p).find(foreign) != std::string::npos);
  remove_archive(p);

  // A file beyond the cap (written with a larger one): compact() keeps every run.
  {
    archive::Archive a(at(p));
    for (int i = 0; read_all(p).size() < 2 * archive::kMinMaxBytes; ++i) a.add(key(i), result(i));
  }
  {
    archive::Archive a(at(p, archive::kMinMaxBytes));
    const long n = a.size();
    CHECK(a.compact().runs_kept == n);
    CHECK(a.size() == n && a.dropped_by_cap() == 0);
  }
  remove_archive(p);

  // The name of a lock file is not an archive's.
  CHECK_THROWS_WITH(archive::Archive(at(fs::path(p.string() + ".lock"))),
                    "ends in '.lock', the name of an archive's lock file");
}

// An existing empty file is an archive with no records, read-only as a writer sees it
// (a writer writes the header into it): listed, not refused, and left as it is.
void test_empty_file() {
  const fs::path p = fresh("empty");
  write_all(p, "");
  {
    archive::ArchiveOptions o = at(p);
    o.read_only = true;
    const archive::Archive a(o);
    CHECK(a.exists());
    CHECK(a.size() == 0);
    CHECK(fs::file_size(p) == 0);
  }
  {
    archive::Archive a(at(p));
    a.add(key(1), result(1));
    CHECK(a.find(key(1)).has_value());
  }
  remove_archive(p);
}

void test_cap_drops_the_oldest() {
  const fs::path p = fresh("cap");
  const std::uint64_t cap = archive::kMinMaxBytes;
  const int n = 1000;  // several times what the cap holds
  {
    archive::Archive a(at(p, cap));
    for (int i = 0; i < n; ++i) {
      a.add(key(i), result(i));
      CHECK(fs::file_size(p) <= cap);
      CHECK(a.find(key(i)).has_value());  // the newest is always kept
    }
    CHECK(a.dropped_by_cap() > 0);
    CHECK(!a.find(key(0)).has_value());
  }
  archive::Archive again(at(p, cap));
  CHECK(again.find(key(n - 1)).has_value());
  CHECK(!again.find(key(0)).has_value());
  CHECK(again.size() > 50 && again.size() < n);
  // What is kept is the newest run of records: oldest first, consecutive, ending at n-1.
  const auto records = again.records();
  const int first =
      static_cast<int>(std::lround((records.front().first.gains.kvc_V_s_per_m2 - 0.1) / 1000));
  CHECK(first + static_cast<int>(records.size()) == n);
  remove_archive(p);
  // One batch of more runs than the cap holds: the newest kept, and every other one counted
  // as dropped (before: 0, only the file's records were counted).
  const fs::path q = fresh("cap_batch");
  archive::Archive b(at(q, cap));
  std::vector<std::pair<std::string, sim::SimulationResult>> batch;
  for (int i = 0; i < 300; ++i) batch.emplace_back(key(i).bytes(), result(i));
  b.add_all(batch);
  CHECK(b.size() < 300 && b.find(key(299)).has_value());
  CHECK(b.dropped_by_cap() == 300 - b.size());
  remove_archive(q);
}

void test_clear_and_refusals() {
  const fs::path p = fresh("clear");
  {
    archive::Archive a(at(p));
    a.add(key(1), result(1));
    a.clear();
    CHECK(a.size() == 0);
  }
  CHECK(archive::Archive(at(p)).size() == 0);
  // A file that is not an archive is refused and left as it is.
  fs::remove(p.string() + ".lock");
  write_all(p, "{\"not\": \"an archive\"}\n");
  CHECK_THROWS_WITH(archive::Archive(at(p)), "is not a flextune archive");
  CHECK(read_all(p) == "{\"not\": \"an archive\"}\n");
  CHECK(!fs::exists(p.string() + ".lock"));  // nothing written beside it either
  // The magic alone, its header cut: damaged, not "does not start with" what it starts with.
  write_all(p, "FTARCHV1");
  CHECK_THROWS_WITH(archive::Archive(at(p)), "a damaged flextune archive (its ");
  CHECK(read_all(p) == "FTARCHV1");
  fs::remove(p);
  // Read-only on a missing file: empty, and nothing created.
  archive::ArchiveOptions ro = at(p);
  ro.read_only = true;
  CHECK(archive::Archive(ro).size() == 0);
  CHECK(!archive::Archive(ro).exists());
  CHECK(!fs::exists(p));
  CHECK_THROWS_WITH(archive::Archive(at(p, 1000)), "max_bytes = 1000");
}

// An archive reached through a symbolic link: one lock file for both names (before, the
// link's "<link>.lock": two writers, one through each name, did not exclude each other),
// and a clear through the link empties the archive, keeping the link a link.
void test_lock_through_a_link() {
  const fs::path p = fresh("linked");
  const fs::path link = fs::temp_directory_path() /
                        ("flextune_test_archive_link_" + std::to_string(::getpid()) + ".ftarc");
  fs::remove(link);
  fs::remove(link.string() + ".lock");
  {
    archive::Archive a(at(p));
    a.add(key(1), result(1));
  }
  fs::create_symlink(p, link);
  CHECK(archive::lock_path(link) == archive::lock_path(p));
  {
    archive::Archive a(at(link));
    a.add(key(2), result(2));
  }
  CHECK(!fs::exists(link.string() + ".lock"));
  CHECK(archive::Archive(at(p)).size() == 2);
  {
    archive::Archive a(at(link));
    a.clear();
  }
  CHECK(fs::is_symlink(link));
  CHECK(archive::Archive(at(p)).size() == 0);
  fs::remove(link);
  remove_archive(p);
}

// Threads sharing one archive (as a schedule's points do): every add kept, every find
// of a key added before answered. Whatever the interleaving, the verdict is the same.
void test_threads() {
  const fs::path p = fresh("threads");
  {
    archive::Archive a(at(p));
    std::vector<std::thread> threads;
    std::atomic<int> misses{0};
    for (int t = 0; t < 4; ++t) {
      threads.emplace_back([&, t] {
        for (int i = 0; i < 200; ++i) {
          const int k = 1000 * t + i;
          a.add(key(k), result(k));
          if (!a.find(key(k))) ++misses;
        }
      });
    }
    for (auto& th : threads) th.join();
    CHECK(misses.load() == 0);
    CHECK(a.size() == 800);
  }
  CHECK(archive::Archive(at(p)).size() == 800);
  remove_archive(p);
}

// A write that finds the lock held says so before it waits: here the lock is held on
// another descriptor (as another process would), and the notice itself lets it go, so
// the add then takes the lock and completes. A watchdog lets it go after 30 s if no
// notice comes, so that a missing notice fails the checks instead of hanging the test.
void test_lock_wait_notice() {
  const fs::path p = fresh("held");
  std::vector<std::string> notices;
  int held_fd = -1;
  std::mutex m;
  std::condition_variable released;
  bool notified = false;
  archive::ArchiveOptions o = at(p);
  o.on_lock_wait = [&](const std::string& message) {
    notices.push_back(message);
    const std::lock_guard<std::mutex> lock(m);
    notified = true;
    released.notify_all();
  };
  {
    archive::Archive a(o);
    a.add(key(1), result(1));
    CHECK(notices.empty());  // nobody held it
    held_fd = ::open(archive::lock_path(p).c_str(), O_RDWR | O_CLOEXEC);
    CHECK(held_fd >= 0);
    CHECK(::flock(held_fd, LOCK_EX | LOCK_NB) == 0);
    std::thread holder([&] {
      std::unique_lock<std::mutex> lock(m);
      released.wait_for(lock, std::chrono::seconds(30), [&] { return notified; });
      ::flock(held_fd, LOCK_UN);
    });
    a.add(key(2), result(2));
    holder.join();
    CHECK(notices.size() == 1);
    if (!notices.empty()) {
      CHECK(notices[0].find(archive::lock_path(p).string()) != std::string::npos);
    }
    CHECK(a.size() == 2);
    ::close(held_fd);
  }
  CHECK(archive::Archive(at(p)).size() == 2);
  remove_archive(p);
}

void test_choose_path() {
  for (const char* off : {"off", "OFF", " Off "}) {
    ::setenv("FLEXTUNE_ARCHIVE", off, 1);
    CHECK(!archive::choose_archive_path(std::nullopt, false));
  }
  CHECK(archive::choose_archive_path(fs::path("x.ftarc"), false) == fs::path("x.ftarc"));
  ::setenv("FLEXTUNE_ARCHIVE", "/tmp/y.ftarc", 1);
  CHECK(archive::choose_archive_path(std::nullopt, false) == fs::path("/tmp/y.ftarc"));
  CHECK(!archive::choose_archive_path(fs::path("x.ftarc"), true));
  ::unsetenv("FLEXTUNE_ARCHIVE");
  ::setenv("XDG_CACHE_HOME", "/tmp/xdg", 1);
  CHECK(archive::choose_archive_path(std::nullopt, false) ==
        fs::path("/tmp/xdg/flextune/archive/oracle-runs.ftarc"));
}

bool same_evaluation(const tune::Evaluation& a, const tune::Evaluation& b) {
  return std::memcmp(&a.objective, &b.objective, sizeof(double)) == 0 && a.feasible == b.feasible &&
         a.unsettled == b.unsettled && a.reason == b.reason &&
         a.requirement_values.size() == b.requirement_values.size() &&
         (a.requirement_values.empty() ||
          std::memcmp(a.requirement_values.data(), b.requirement_values.data(),
                      sizeof(double) * a.requirement_values.size()) == 0);
}

void test_archived_objective() {
  const fs::path p = fresh("objective");
  const tune::Task task;
  const tune::OracleObjective oracle(plant::ArmParams{}, task, {"kvc"}, "mpid", {},
                                     {{sim::Metric::criterion, 1.0}},
                                     {sim::Metric::settling_time_s});
  const std::vector<std::vector<double>> points = {{0}, {2e5}, {8e5}, {2e5}, {3e6}};
  const std::vector<tune::Evaluation> want = oracle.evaluate_all(points);
  archive::Archive a(at(p));
  {
    const tune::ArchivedObjective archived(oracle, a);
    const tune::Evaluation first = archived.evaluate(points[1].data());  // a miss: run
    CHECK(same_evaluation(first, want[1]));
    // A batch with one point held, one given twice: only the three new ones run.
    const std::vector<tune::Evaluation> got = archived.evaluate_all(points);
    for (std::size_t i = 0; i < points.size(); ++i) CHECK(same_evaluation(got[i], want[i]));
    CHECK(archived.evaluations() == 6);
    CHECK(archived.oracle_runs() == 4);
    CHECK(archived.archive_hits() == 2);
    CHECK(a.size() == 4);
  }
  {
    // Another objective (as the next study would build): every run from the archive.
    const tune::ArchivedObjective again(oracle, a);
    const std::vector<tune::Evaluation> got = again.evaluate_all(points);
    for (std::size_t i = 0; i < points.size(); ++i) CHECK(same_evaluation(got[i], want[i]));
    CHECK(again.oracle_runs() == 0);
    CHECK(again.archive_hits() == 5);
    // The all-metrics run is another key (it observes more): run once, then held.
    const sim::SimulationResult all = again.simulate_all_metrics(points[1].data());
    CHECK(again.oracle_runs() == 1);
    const sim::SimulationResult held = again.simulate_all_metrics(points[1].data());
    CHECK(again.oracle_runs() == 1);
    CHECK(std::memcmp(&all.criteria, &held.criteria, sizeof all.criteria) == 0);
  }
  {
    // Another objective observing other metrics: not served by those records.
    const tune::OracleObjective plain(plant::ArmParams{}, task, {"kvc"});
    const tune::ArchivedObjective other(plain, a);
    (void)other.evaluate(points[1].data());
    CHECK(other.oracle_runs() == 1);
  }
  remove_archive(p);
}

}  // namespace

int main() {
  test_key_settling_bound();
  test_result_layouts();
  test_key_is_exact();
  test_lookup_and_partial_key();
  test_torn_tail_and_corrupt_record();
  test_compact();
  test_compact_keeps_what_it_cannot_read();
  test_empty_file();
  test_cap_drops_the_oldest();
  test_clear_and_refusals();
  test_threads();
  test_lock_through_a_link();
  test_lock_wait_notice();
  test_choose_path();
  test_archived_objective();
  return flextune_test::report();
}
