// The archive's cost per operation against the oracle's per run (docs/archive.md), on an
// archive of `records` records (default 20 000) in the temporary folder:
//   key      OracleObjective::run_key + RunKey::bytes (once per evaluation)
//   hit      Archive::find of a key held (decodes the result)
//   miss     Archive::find of a key not held
//   append1  Archive::add_all of one run (lock file, read-what-others-wrote, write)
//   append64 Archive::add_all of 64 runs, per run (a batch's misses)
//   load     opening the archive, per record
//   oracle   OracleObjective::run (a single run) and run_all of 64 points (per run)
// Each figure is the median of 7 repetitions. Usage: archive_cost [records]
#include <flextune/archive/archive.hpp>
#include <flextune/tune/objective.hpp>

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

using namespace flextune;
using clock_type = std::chrono::steady_clock;

namespace {

// Median over 7 repetitions of the time per operation of `body`, which does `ops` of them.
double per_op_s(long ops, const std::function<void()>& body) {
  std::vector<double> t;
  for (int rep = 0; rep < 7; ++rep) {
    const auto t0 = clock_type::now();
    body();
    t.push_back(std::chrono::duration<double>(clock_type::now() - t0).count() / ops);
  }
  std::sort(t.begin(), t.end());
  return t[3];
}

sim::SimulationResult fake_result(double kvc) {
  sim::SimulationResult r;
  r.stable = r.settled = true;
  r.reason = "completed";
  r.t_end_s = 10;
  r.criteria.criterion = 1e-4 + kvc * 1e-12;
  r.criteria.final_error_rad = 1e-5;
  r.rhs_evaluations = 26000;
  r.steps = 2000;
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  const long records = argc > 1 ? std::atol(argv[1]) : 20000;
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() /
      ("flextune_archive_cost_" + std::to_string(::getpid()) + ".ftarc");
  std::filesystem::remove(path);
  const tune::OracleObjective oracle(plant::ArmParams{}, tune::Task{}, {"kvc"});
  auto kvc_of = [](long i) { return 1e6 * static_cast<double>(i) / 1e5 + 0.5; };
  archive::ArchiveOptions options;
  options.path = path;
  double append64 = 0, append1 = 0;
  {
    archive::Archive a(options);
    // Fill it in batches of 64 (timed: the append of a batch's misses).
    long next = 0;
    std::vector<double> batch_times;
    while (next < records) {
      std::vector<std::pair<std::string, sim::SimulationResult>> runs;
      for (int j = 0; j < 64 && next < records; ++j, ++next) {
        const double kvc = kvc_of(next);
        runs.emplace_back(oracle.run_key(&kvc).bytes(), fake_result(kvc));
      }
      const auto t0 = clock_type::now();
      a.add_all(runs);
      batch_times.push_back(std::chrono::duration<double>(clock_type::now() - t0).count() /
                            static_cast<double>(runs.size()));
    }
    std::sort(batch_times.begin(), batch_times.end());
    append64 = batch_times[batch_times.size() / 2];
    append1 = per_op_s(200, [&] {
      for (int j = 0; j < 200; ++j) {
        const double kvc = kvc_of(next++);
        a.add_all({{oracle.run_key(&kvc).bytes(), fake_result(kvc)}});
      }
    });
  }
  archive::Archive a(options);
  const long held = a.size();
  const double load = per_op_s(held, [&] { archive::Archive again(options); });
  std::vector<std::string> keys;
  for (long i = 0; i < 1000; ++i) {
    const double kvc = kvc_of(i * (records / 1000));
    keys.push_back(oracle.run_key(&kvc).bytes());
  }
  const double key = per_op_s(1000, [&] {
    for (long i = 0; i < 1000; ++i) {
      const double kvc = kvc_of(i);
      if (oracle.run_key(&kvc).bytes().empty()) std::abort();
    }
  });
  const double hit = per_op_s(1000, [&] {
    for (const auto& k : keys)
      if (!a.find(k)) std::abort();
  });
  const double miss = per_op_s(1000,
                               [&] {
                                 for (long i = 0; i < 1000; ++i) {
                                   const double kvc = -1.0 - static_cast<double>(i);
                                   if (a.find(oracle.run_key(&kvc).bytes())) std::abort();
                                 }
                               }) -
                      key;  // the miss's own cost, without building its key
  // The oracle: the default task, Kvc across [0, 1e6].
  const double single = per_op_s(100, [&] {
    for (int i = 0; i < 100; ++i) {
      const double kvc = 1e4 * i;
      (void)oracle.run(&kvc);
    }
  });
  std::vector<std::vector<double>> points;
  for (int i = 0; i < 64; ++i) points.push_back({1.5e4 * i});
  const double batch = per_op_s(64, [&] { (void)oracle.run_all(points); });
  std::printf("archive of %ld records, %.1f MiB (%s)\n", held,
              static_cast<double>(a.file_bytes()) / (1 << 20), path.c_str());
  std::printf("  %-9s %9.2f us\n", "key", 1e6 * key);
  std::printf("  %-9s %9.2f us\n", "hit", 1e6 * hit);
  std::printf("  %-9s %9.2f us\n", "miss", 1e6 * miss);
  std::printf("  %-9s %9.2f us\n", "append1", 1e6 * append1);
  std::printf("  %-9s %9.2f us per run\n", "append64", 1e6 * append64);
  std::printf("  %-9s %9.2f us per record\n", "load", 1e6 * load);
  std::printf("oracle: single run %.1f us, batch of 64 %.1f us per run\n", 1e6 * single,
              1e6 * batch);
  std::printf("a miss, single run: key + miss + append1 = %.1f us, %.1f %% of the run\n",
              1e6 * (key + miss + append1), 100 * (key + miss + append1) / single);
  std::printf("a miss, in a batch: key + miss + append64 = %.1f us, %.1f %% of a batch run\n",
              1e6 * (key + miss + append64), 100 * (key + miss + append64) / batch);
  std::printf("a hit: key + hit = %.1f us, %.2f %% of a single run\n", 1e6 * (key + hit),
              100 * (key + hit) / single);
  std::filesystem::remove(path);
  std::filesystem::remove(path.string() + ".lock");
  return 0;
}
