// Data set generation when saving fails (a full disk, a file size limit) or a pattern
// throws: the run stops cleanly (workers joined, no std::terminate), the error names the
// file and the system's reason, the last good checkpoint stays on disk, and a rerun
// resumes from exactly its rows. And a second run on the same file while one holds it.
#include <flextune/data/generate.hpp>
#include <flextune/io/csv.hpp>
#include <flextune/surrogate/adaptive_design.hpp>

#include "check.hpp"

#include <signal.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <thread>

using namespace flextune::data;
namespace fs = std::filesystem;

namespace {

fs::path make_temp_dir() {
  std::string tmpl = (fs::temp_directory_path() / "flextune-gen-XXXXXX").string();
  if (::mkdtemp(tmpl.data()) == nullptr) {
    std::perror("mkdtemp");
    std::exit(1);
  }
  return tmpl;
}

// Rows in a data set file, counted from the file itself.
std::size_t rows_in(const fs::path& csv) {
  return flextune::io::read_csv(csv).rows.size();
}

bool temporary_files_left(const fs::path& dir) {
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().filename().string().find(".tmp") != std::string::npos) return true;
  }
  return false;
}

// A file size limit (RLIMIT_FSIZE) makes every write beyond it fail with EFBIG, as a
// full disk fails with ENOSPC, without root or a small file system. SIGXFSZ is ignored so
// the write returns the error instead of killing the process. Restored on destruction.
class FileSizeLimit {
 public:
  FileSizeLimit() {
    ::getrlimit(RLIMIT_FSIZE, &saved_);
    old_handler_ = ::signal(SIGXFSZ, SIG_IGN);
  }
  void set(rlim_t bytes) {
    struct rlimit limit = saved_;
    limit.rlim_cur = bytes;
    CHECK(::setrlimit(RLIMIT_FSIZE, &limit) == 0);
  }
  void lift() { ::setrlimit(RLIMIT_FSIZE, &saved_); }
  ~FileSizeLimit() {
    lift();
    ::signal(SIGXFSZ, old_handler_);
  }

 private:
  struct rlimit saved_ {};
  void (*old_handler_)(int) = nullptr;
};

GenerateOptions small_run(const fs::path& out) {
  GenerateOptions o;
  o.n = 40;
  o.seed = 7;
  o.threads = 1;
  o.out = out;
  return o;
}

// A periodic checkpoint fails while the worker is still running (it used to escape the
// coordinating loop with the worker joinable: std::terminate, exit 134, all rows lost).
void periodic_checkpoint_fails(const fs::path& dir) {
  GenerateOptions o = small_run(dir / "d.csv");
  o.checkpoint_interval_s = 1e-9;  // a checkpoint whenever a row has finished
  FileSizeLimit limit;
  std::size_t rows_saved = 0;
  bool armed = false;
  // Once a checkpoint is on disk, limit files to its size: the next, larger, one fails.
  // Armed from the evaluator (the one thread, threads = 1), which holds its second chunk
  // until the first chunk's checkpoint exists: so a checkpoint fails while chunks remain,
  // however the threads are scheduled (armed from the progress callback, a loaded machine
  // could finish every chunk before the first checkpoint, and nothing failed).
  int chunks = 0;
  o.evaluator = [&](const GenerateOptions& options, const std::vector<std::vector<double>>& x) {
    if (chunks++ > 0 && !armed) {
      while (!fs::exists(o.out)) std::this_thread::sleep_for(std::chrono::milliseconds(1));
      rows_saved = rows_in(o.out);
      limit.set(static_cast<rlim_t>(fs::file_size(o.out)));
      armed = true;
    }
    return evaluate_chunk(options, x);
  };
  std::string message;
  bool runtime_error = false;
  try {
    (void)generate(o);
  } catch (const std::runtime_error& e) {
    runtime_error = true;
    message = e.what();
  }
  o.evaluator = {};
  limit.lift();
  CHECK(armed);
  CHECK(runtime_error);
  CHECK(message.find(o.out.string()) != std::string::npos);
  CHECK(message.find(std::strerror(EFBIG)) != std::string::npos);
  CHECK(rows_saved >= 1);
  CHECK(rows_in(o.out) == rows_saved);  // the last good checkpoint survived
  CHECK(!temporary_files_left(dir));

  // The condition gone, a rerun resumes from those rows and ends where an uninterrupted
  // run ends.
  GenerateSummary summary;
  const Dataset resumed = generate(o, {}, &summary);
  CHECK(summary.resumed_rows == rows_saved);
  CHECK(summary.computed_rows == o.n - rows_saved);
  CHECK(summary.complete);
  GenerateOptions memory = o;
  memory.out.clear();
  const Dataset reference = generate(memory);
  CHECK(resumed.inputs == reference.inputs);
  CHECK(resumed.criterion == reference.criterion);
}

// A pattern throws and the final checkpoint then fails too: the pattern's error (its type
// decides the exit code) is reported, and the lost save is not hidden either.
void worker_failure_then_save_failure(const fs::path& dir) {
  GenerateOptions o = small_run(dir / "w.csv");
  o.checkpoint_interval_s = 1e9;  // only the final checkpoint
  std::vector<std::vector<double>> points = design_points(o);
  points[5][1] = -1.0;  // a negative payload: build_arm throws std::invalid_argument
  FileSizeLimit limit;
  const auto progress = [&](const Progress&) {
    limit.set(1);  // every later write fails
    return true;
  };
  std::string message;
  bool invalid_argument = false;
  try {
    (void)evaluate_points(o, points, generation_provenance(o), false, progress);
  } catch (const std::invalid_argument& e) {
    invalid_argument = true;
    message = e.what();
  } catch (const std::exception& e) {
    message = e.what();
  }
  limit.lift();
  CHECK(invalid_argument);
  CHECK(message.find("Mt (payload mass, kg) = -1") != std::string::npos);
  CHECK(message.find(o.out.string()) != std::string::npos);
  CHECK(message.find(std::strerror(EFBIG)) != std::string::npos);
  CHECK(!temporary_files_left(dir));
}

// A progress callback that throws stops the run like one that returns false: workers
// joined, the rows finished so far saved, the callback's exception passed on. It throws
// at its first call, which comes after the first chunk's rows and whatever else finished
// before the coordinating loop woke (how many is up to the threads' timing, so only "at
// least one" is checked: the batch oracle finishes this 40-row run in a few chunks).
void progress_callback_throws(const fs::path& dir) {
  GenerateOptions o = small_run(dir / "p.csv");
  std::size_t rows_reported = 0;
  const auto progress = [&](const Progress& p) -> bool {
    rows_reported = p.done;
    throw std::runtime_error("stopped by the caller");
  };
  CHECK_THROWS_WITH((void)generate(o, progress), "stopped by the caller");
  CHECK(rows_reported >= 1);
  CHECK(rows_in(o.out) >= rows_reported);
}

// Another run holds the data set's lock: the default refuses at once, naming the file,
// and writes nothing; `wait` blocks until it is free, then resumes what that run wrote.
void second_run_on_one_file(const fs::path& dir) {
  GenerateOptions o = small_run(dir / "l.csv");
  o.n = 8;
  {
    const flextune::io::FileLock other(lock_path(o.out), false, "the other run");
    CHECK_THROWS(generate(o), std::runtime_error);
    CHECK_THROWS_WITH(generate(o), "data set " + o.out.string() +
                                       " is being written by another run (it holds " +
                                       lock_path(o.out).string());
    // A staged design holds the lock too (once for all its stages).
    CHECK_THROWS_WITH(flextune::surrogate::generate_adaptive(o, {}),
                      "is being written by another run");
    CHECK(!fs::exists(o.out));
    CHECK(!fs::exists(sidecar_path(o.out)));
  }
  // Through a symlink the lock is the target's.
  fs::create_symlink(o.out, dir / "alias.csv");
  CHECK(lock_path(dir / "alias.csv") == lock_path(o.out));

  // While this thread holds the lock, a waiting run must not start; this thread then
  // writes the complete data set (as the other run would) and releases. The waiting run
  // then finds every row there.
  GenerateOptions memory = o;
  memory.out.clear();
  const Dataset complete = generate(memory);
  GenerateOptions waiting = o;
  waiting.out_lock = GenerateOptions::OutLock::wait;
  GenerateSummary summary;
  std::string second_error;
  std::thread second;
  {
    const flextune::io::FileLock first(lock_path(o.out), false, "the first run");
    second = std::thread([&] {
      try {
        (void)generate(waiting, {}, &summary);
      } catch (const std::exception& e) {
        second_error = e.what();
      }
    });
    Dataset written = complete;
    written.provenance = generation_provenance(o);
    save_dataset(written, o.out);
  }
  second.join();
  CHECK(second_error.empty());
  CHECK(summary.resumed_rows == o.n);
  CHECK(summary.computed_rows == 0);
  CHECK(!fs::exists(lock_path(o.out)));
}

}  // namespace

int main() {
  const fs::path dir = make_temp_dir();
  periodic_checkpoint_fails(dir);
  worker_failure_then_save_failure(dir);
  progress_callback_throws(dir);
  second_run_on_one_file(dir);
  fs::remove_all(dir);
  return flextune_test::report();
}
