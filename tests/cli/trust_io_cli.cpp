// Saving through the CLI, in cases that need a setup a ctest command line cannot make: a
// symlink, a FIFO, a device, an output that is an input, an empty file name, a run that
// holds the lock, a file size limit standing in for a full disk.
//   trust_io_cli <flextune binary> <scenario> <tests folder>
// Each scenario makes a fresh temporary folder, runs the binary there and checks its exit
// code, its message and what is on disk afterwards.
#include "check.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

std::string g_cli;
fs::path g_tests;  // the repository's tests/ folder (read-only inputs)
fs::path g_dir;    // this scenario's temporary folder, the working directory of each run

struct Run {
  int exit_code = -1;  ///< -1 when killed by a signal
  int signal = 0;
  std::string output;  ///< stdout and stderr together
};

// Runs the CLI in g_dir with `args`; `env` entries are set in the child; a finite
// `file_size_limit` makes writes beyond it fail with EFBIG (SIGXFSZ ignored).
Run run(const std::vector<std::string>& args, const std::vector<std::string>& env = {},
        rlim_t file_size_limit = RLIM_INFINITY) {
  int out[2];
  if (::pipe(out) != 0) std::abort();
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::dup2(out[1], STDOUT_FILENO);
    ::dup2(out[1], STDERR_FILENO);
    ::close(out[0]);
    ::close(out[1]);
    if (::chdir(g_dir.c_str()) != 0) ::_exit(126);
    for (const std::string& e : env) ::putenv(const_cast<char*>(e.c_str()));
    if (file_size_limit != RLIM_INFINITY) {
      ::signal(SIGXFSZ, SIG_IGN);  // inherited across exec
      struct rlimit limit {};
      ::getrlimit(RLIMIT_FSIZE, &limit);
      limit.rlim_cur = file_size_limit;
      ::setrlimit(RLIMIT_FSIZE, &limit);
    }
    std::vector<char*> argv{const_cast<char*>(g_cli.c_str())};
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(g_cli.c_str(), argv.data());
    ::_exit(127);
  }
  ::close(out[1]);
  Run r;
  char buf[4096];
  ssize_t got = 0;
  while ((got = ::read(out[0], buf, sizeof buf)) > 0) r.output.append(buf, got);
  ::close(out[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  if (WIFEXITED(status)) r.exit_code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) r.signal = WTERMSIG(status);
  std::string shown;
  for (const std::string& a : args) shown += " '" + a + "'";
  std::fprintf(stderr, "$ flextune%s\n  exit %d%s\n%s", shown.c_str(), r.exit_code,
               r.signal ? (" signal " + std::to_string(r.signal)).c_str() : "", r.output.c_str());
  return r;
}

bool contains(const Run& r, const std::string& text) {
  const bool found = r.output.find(text) != std::string::npos;
  if (!found) std::fprintf(stderr, "  (expected the output to contain: %s)\n", text.c_str());
  return found;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void put(const fs::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
}

std::size_t csv_rows(const fs::path& p) {
  if (!fs::exists(p)) return 0;
  std::size_t lines = 0;
  for (char c : slurp(p)) lines += c == '\n';
  return lines > 0 ? lines - 1 : 0;  // the header
}

fs::path data(const std::string& name) {
  return g_tests / "surrogate" / "data" / name;
}
fs::path example(const std::string& name) {
  return g_tests.parent_path() / "examples" / "adaptive" / name;
}

// ---- Class: saving replaces what the path names.

// Writing through a symlink writes its target; the link stays a link.
void symlink_out() {
  put(g_dir / "real.csv", "old\n");
  fs::create_symlink("real.csv", g_dir / "link.csv");
  const Run r = run({"predict", "--model", data("model.json"), "--input", data("cases.csv"),
                     "--out", "link.csv"});
  CHECK(r.exit_code == 0);
  CHECK(fs::is_symlink(g_dir / "link.csv"));
  CHECK(slurp(g_dir / "real.csv").rfind("case,theta_ref_deg", 0) == 0);
  // A dangling link: the target is created.
  fs::create_symlink("later.csv", g_dir / "dangling.csv");
  const Run d = run({"simulate", "--csv", "dangling.csv"});
  CHECK(d.exit_code == 0);
  CHECK(fs::is_symlink(g_dir / "dangling.csv"));
  CHECK(slurp(g_dir / "later.csv").rfind("kvc,t_s,theta_deg,", 0) == 0);
}

// A FIFO is written in place (a reader gets the CSV), never replaced by a file.
void fifo_out() {
  const fs::path fifo = g_dir / "pipe";
  CHECK(::mkfifo(fifo.c_str(), 0644) == 0);
  // Opened before the run, so the CLI's open for writing finds a reader; the predictions
  // (a few hundred bytes) fit in the pipe's buffer until read.
  const int reader = ::open(fifo.c_str(), O_RDONLY | O_NONBLOCK);
  const Run r = run(
      {"predict", "--model", data("model.json"), "--input", data("cases.csv"), "--out", "pipe"});
  CHECK(r.exit_code == 0);
  std::string got;
  char buf[4096];
  ssize_t n = 0;
  while ((n = ::read(reader, buf, sizeof buf)) > 0) got.append(buf, n);
  ::close(reader);
  CHECK(got.rfind("case,theta_ref_deg,payload_kg,kp,kd,kvc,criterion_predicted", 0) == 0);
  struct stat st {};
  CHECK(::lstat(fifo.c_str(), &st) == 0 && S_ISFIFO(st.st_mode));
}

// A character device stays a device: first one made here, then (only if that one
// survived, so a broken writer never reaches it) the system's /dev/null.
void device_out() {
  const fs::path dev = g_dir / "null";
  if (::mknod(dev.c_str(), S_IFCHR | 0666, makedev(1, 3)) != 0) {
    CHECK(::geteuid() != 0);  // the CI runs as root, where this case is required
    std::fprintf(stderr, "mknod: %s (not root): device case not run\n", std::strerror(errno));
    return;
  }
  const Run r = run({"simulate", "--csv", "null"});
  CHECK(r.exit_code == 0);
  struct stat st {};
  const bool still_device = ::lstat(dev.c_str(), &st) == 0 && S_ISCHR(st.st_mode);
  CHECK(still_device);
  if (!still_device) return;
  const Run n = run({"simulate", "--csv", "/dev/null"});
  CHECK(n.exit_code == 0);
  CHECK(::lstat("/dev/null", &st) == 0 && S_ISCHR(st.st_mode) && st.st_rdev == makedev(1, 3));
}

// An output that is one of the command's inputs (or another of its outputs) is refused
// with exit 2 naming both options and the path, and the input is left as it was.
void output_is_input() {
  fs::copy_file(data("small.csv"), g_dir / "t.csv");
  fs::copy_file(data("small.csv.meta.json"), g_dir / "t.csv.meta.json");
  const std::string original = slurp(g_dir / "t.csv");
  Run r = run({"train", "--data", "t.csv", "--out", "t.csv"});
  CHECK(r.exit_code == 2);
  CHECK(contains(r, "--out t.csv is the same file as --data t.csv"));
  fs::create_symlink("t.csv", g_dir / "alias.csv");
  r = run({"train", "--data", "t.csv", "--out", "alias.csv"});
  CHECK(r.exit_code == 2);
  CHECK(contains(r, "--out alias.csv is the same file as --data t.csv"));
  fs::copy_file(data("small.csv"), g_dir / "u.csv");
  fs::copy_file(data("small.csv.meta.json"), g_dir / "u.csv.meta.json");
  r = run({"train", "--data", "t.csv", "--test-data", "u.csv", "--out", "u.csv"});
  CHECK(r.exit_code == 2);
  CHECK(contains(r, "--out u.csv is the same file as --test-data u.csv"));
  r = run({"train", "--data", "t.csv", "--out", "m.svg", "--plot", "./m.svg"});
  CHECK(r.exit_code == 2);
  CHECK(contains(r, "--plot ./m.svg is the same file as --out m.svg"));
  CHECK(slurp(g_dir / "t.csv") == original);
  CHECK(slurp(g_dir / "u.csv") == original);

  fs::copy_file(data("cases.csv"), g_dir / "cases.csv");
  r = run({"predict", "--model", data("model.json"), "--input", "cases.csv", "--out", "cases.csv"});
  CHECK(r.exit_code == 2);
  CHECK(contains(r, "--out cases.csv is the same file as --input cases.csv"));
  CHECK(slurp(g_dir / "cases.csv") == slurp(data("cases.csv")));

  put(g_dir / "domain.json", "{\"kvc\": [0, 5e5]}\n");
  r = run(
      {"dataset", "--n", "4", "--threads", "1", "--domain", "domain.json", "--out", "domain.json"});
  CHECK(r.exit_code == 2);
  CHECK(contains(r, "--out domain.json is the same file as --domain domain.json"));
  CHECK(slurp(g_dir / "domain.json") == "{\"kvc\": [0, 5e5]}\n");
  put(g_dir / "plant.json", "{\"EI\": 12.6}\n");
  r = run(
      {"dataset", "--n", "4", "--threads", "1", "--plant", "plant.json", "--out", "plant.json"});
  CHECK(r.exit_code == 2);
  CHECK(contains(r, "--out plant.json is the same file as --plant plant.json"));
  r = run({"simulate", "--plant", "plant.json", "--csv", "plant.json"});
  CHECK(r.exit_code == 2);
  CHECK(contains(r, "--csv plant.json is the same file as --plant plant.json"));
  CHECK(slurp(g_dir / "plant.json") == "{\"EI\": 12.6}\n");

  fs::copy_file(example("case_b_plant.json"), g_dir / "b.json");
  r = run({"adaptive", "--plant", "b.json", "--reference", example("case_b_reference.json"),
           "--t-final", "1", "--csv", "b.json"});
  CHECK(r.exit_code == 2);
  CHECK(contains(r, "--csv b.json is the same file as --plant b.json"));
  CHECK(slurp(g_dir / "b.json") == slurp(example("case_b_plant.json")));
}

// An empty file name is refused (exit 2, naming the option) by every command that
// writes; `dataset --out ""` used to exit 0 having written nothing.
void empty_output_name() {
  const std::string M = data("model.json");
  const std::vector<std::vector<std::string>> cases = {
      {"dataset", "--n", "4", "--threads", "1", "--out", ""},
      {"train", "--data", data("small.csv"), "--out", ""},
      {"train", "--data", data("small.csv"), "--out", "m.json", "--plot", ""},
      {"predict", "--model", M, "--input", data("cases.csv"), "--out", ""},
      {"simulate", "--csv", ""},
      {"simulate", "--plot", ""},
      {"tune", "--model", M, "--plot", ""},
      {"sweep", "--model", M, "--points", "2", "--plot", ""},
      {"compare", "--model", M, "--plot", ""},
      {"adaptive", "--plant", example("case_b_plant.json"), "--reference",
       example("case_b_reference.json"), "--t-final", "1", "--csv", ""},
      {"adaptive", "--plant", example("case_b_plant.json"), "--reference",
       example("case_b_reference.json"), "--t-final", "1", "--plot", ""},
  };
  for (const auto& args : cases) {
    const Run r = run(args);
    CHECK(r.exit_code == 2);
    CHECK(contains(r, args[args.size() - 2] + ": empty file name"));
  }
  CHECK(!fs::exists(g_dir / "m.json"));
}

// Another run holds the data set's lock: a second `dataset` refuses at once (exit 1,
// naming the file) and writes nothing. A lock file without a holder does not block.
void concurrent_dataset() {
  const int fd = ::open((g_dir / "d.csv.lock").c_str(), O_RDWR | O_CREAT, 0644);
  CHECK(fd >= 0 && ::flock(fd, LOCK_EX) == 0);
  const Run r = run({"dataset", "--n", "4", "--threads", "1", "--out", "d.csv"});
  CHECK(r.exit_code == 1);
  CHECK(contains(r, "data set d.csv is being written by another run (it holds"));
  CHECK(!fs::exists(g_dir / "d.csv"));
  CHECK(!fs::exists(g_dir / "d.csv.meta.json"));
  ::close(fd);  // the holder is gone, its lock file is still there
  const Run again = run({"dataset", "--n", "4", "--threads", "1", "--out", "d.csv"});
  CHECK(again.exit_code == 0);
  CHECK(csv_rows(g_dir / "d.csv") == 4);
}

// ---- Class: a failed save crashes and loses everything.

// A write failing mid-run (a file size limit: writes fail with EFBIG, as on a full disk)
// ends with exit 1 naming the file and the error, not with std::terminate (exit 134);
// a rerun then resumes from what the last good checkpoint holds. 250 patterns on one
// thread take over the 1 s between checkpoints, so a periodic checkpoint fails.
void dataset_write_fails() {
  const Run r = run({"dataset", "--n", "250", "--threads", "1", "--out", "d.csv"}, {}, 4096);
  CHECK(r.signal == 0);
  CHECK(r.exit_code == 1);
  CHECK(contains(r, "saving the data set d.csv failed"));
  CHECK(contains(r, std::strerror(EFBIG)));
  const std::size_t kept = csv_rows(g_dir / "d.csv");
  const Run again = run({"dataset", "--n", "250", "--threads", "1", "--out", "d.csv"});
  CHECK(again.exit_code == 0);
  CHECK(contains(again, "computed, " + std::to_string(kept) + " resumed"));
  CHECK(csv_rows(g_dir / "d.csv") == 250);
}

// The same while `tune` builds the default surrogate into a cache where writes fail.
void tune_cache_write_fails() {
  const std::string cache = "XDG_CACHE_HOME=" + (g_dir / "cache").string();
  const Run r = run({"tune", "--strategy", "surrogate"}, {cache}, 4096);
  CHECK(r.signal == 0);
  CHECK(r.exit_code == 1);
  CHECK(contains(r, (g_dir / "cache" / "flextune").string()));
  CHECK(contains(r, "data.csv failed"));
  CHECK(contains(r, std::strerror(EFBIG)));
  // A cache folder that cannot be made (under a regular file): exit 1 naming it.
  put(g_dir / "plain", "x");
  const Run f =
      run({"tune", "--strategy", "surrogate"}, {"XDG_CACHE_HOME=" + (g_dir / "plain").string()});
  CHECK(f.exit_code == 1);
  CHECK(contains(f, (g_dir / "plain" / "flextune").string()));
}

// ---- Class: output checked only at the end.

// When writing the plot fails after the work (here gnuplot's files exceed a file size
// limit), the result has been printed already, and the exit code is 1.
void result_before_plot() {
  const std::string M = data("model.json");
  const Run t = run({"tune", "--model", M, "--plot", "t.svg"}, {}, 2000);
  CHECK(t.exit_code == 1);
  CHECK(contains(t, "kvc = "));
  const Run c = run({"compare", "--model", M, "--plot", "c.svg"}, {}, 2000);
  CHECK(c.exit_code == 1);
  CHECK(contains(c, "adaptive PID"));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: trust_io_cli <flextune> <scenario> <tests folder>\n");
    return 2;
  }
  g_cli = argv[1];
  g_tests = argv[3];
  const std::map<std::string, std::function<void()>> scenarios = {
      {"symlink_out", symlink_out},
      {"fifo_out", fifo_out},
      {"device_out", device_out},
      {"output_is_input", output_is_input},
      {"empty_output_name", empty_output_name},
      {"concurrent_dataset", concurrent_dataset},
      {"dataset_write_fails", dataset_write_fails},
      {"tune_cache_write_fails", tune_cache_write_fails},
      {"result_before_plot", result_before_plot},
  };
  const auto it = scenarios.find(argv[2]);
  if (it == scenarios.end()) {
    std::fprintf(stderr, "unknown scenario %s\n", argv[2]);
    return 2;
  }
  std::string tmpl = (fs::temp_directory_path() / "flextune-cli-XXXXXX").string();
  if (::mkdtemp(tmpl.data()) == nullptr) return 2;
  g_dir = tmpl;
  it->second();
  fs::remove_all(g_dir);
  return flextune_test::report();
}
