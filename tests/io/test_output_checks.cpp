// The checks a command makes on its outputs before any work (io::check_writable,
// io::check_outputs), and the lock two runs on one output take (io::FileLock).
#include <flextune/io/atomic_file.hpp>
#include <flextune/io/file_lock.hpp>

#include "check.hpp"

#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

namespace fs = std::filesystem;
using flextune::io::check_outputs;
using flextune::io::check_writable;
using flextune::io::FileLock;

namespace {

fs::path make_temp_dir() {
  std::string tmpl = (fs::temp_directory_path() / "flextune-io-XXXXXX").string();
  if (::mkdtemp(tmpl.data()) == nullptr) {
    std::perror("mkdtemp");
    std::exit(1);
  }
  return tmpl;
}

std::size_t entries(const fs::path& dir) {
  std::size_t n = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++n;
  return n;
}

void writable_checks(const fs::path& dir) {
  CHECK_THROWS(check_writable("", "--out"), std::invalid_argument);
  CHECK_THROWS_WITH(check_writable("", "--out"), "--out: empty file name");

  const fs::path missing = dir / "no_such_folder" / "d.csv";
  CHECK_THROWS(check_writable(missing, "--out"), std::runtime_error);
  CHECK_THROWS_WITH(check_writable(missing, "--out"),
                    "--out: cannot write " + missing.string() + ": folder " +
                        (dir / "no_such_folder").string() + " does not exist");

  // A path under a regular file fails for every user, root included.
  const fs::path file = dir / "plain.txt";
  std::ofstream(file) << "x";
  CHECK_THROWS_WITH(check_writable(file / "d.csv", "--csv"),
                    "--csv: cannot write " + (file / "d.csv").string() + ": " + file.string() +
                        " is not a folder");

  fs::create_directories(dir / "sub");
  CHECK_THROWS_WITH(check_writable(dir / "sub", "--plot"),
                    "--plot: cannot write " + (dir / "sub").string() + ": it is a folder");

  // A dangling link is checked at its target's folder, and named with its target.
  fs::create_symlink(missing, dir / "link.csv");
  CHECK_THROWS_WITH(check_writable(dir / "link.csv", "--out"),
                    (dir / "link.csv").string() + " (a link to " + missing.string() + "): folder " +
                        (dir / "no_such_folder").string() + " does not exist");

  // Writable: nothing is created by the check.
  const std::size_t before = entries(dir);
  check_writable(dir / "new.csv", "--out");
  check_writable(file, "--out");
  CHECK(entries(dir) == before);
  // A FIFO is written in place: its folder's permissions do not matter.
  CHECK(::mkfifo((dir / "pipe").c_str(), 0644) == 0);
  check_writable(dir / "pipe", "--out");
  fs::remove_all(dir / "sub");
  fs::remove(dir / "link.csv");
  fs::remove(dir / "pipe");
  fs::remove(file);
}

void output_not_an_input(const fs::path& dir) {
  const fs::path data = dir / "t.csv";
  std::ofstream(data) << "a,b\n1,2\n";
  CHECK_THROWS(check_outputs({{"--out", data}}, {{"--data", data}}), std::invalid_argument);
  CHECK_THROWS_WITH(check_outputs({{"--out", data}}, {{"--data", data}}),
                    "--out " + data.string() + " is the same file as --data " + data.string());
  // Through a symlink, a hard link, or another spelling of the path.
  fs::create_symlink(data, dir / "link.csv");
  CHECK_THROWS_WITH(check_outputs({{"--out", dir / "link.csv"}}, {{"--test-data", data}}),
                    "is the same file as --test-data");
  fs::create_hard_link(data, dir / "hard.csv");
  CHECK_THROWS_WITH(check_outputs({{"--out", data}}, {{"--input", dir / "hard.csv"}}),
                    "is the same file as --input");
  CHECK_THROWS_WITH(check_outputs({{"--out", dir / "." / "t.csv"}}, {{"--data", data}}),
                    "is the same file as --data");
  // Two outputs into one new file.
  CHECK_THROWS_WITH(check_outputs({{"--out", dir / "m.png"}, {"--plot", dir / "." / "m.png"}}, {}),
                    "--plot " + (dir / "." / "m.png").string() + " is the same file as --out");
  // Distinct files, and options not given (empty), pass.
  check_outputs({{"--out", dir / "model.json"}, {"--plot", ""}}, {{"--data", data}, {"--x", ""}});
  fs::remove(dir / "link.csv");
  fs::remove(dir / "hard.csv");
  fs::remove(data);
}

void lock_excludes_a_second_run(const fs::path& dir) {
  const fs::path lock_path = dir / "d.csv.lock";
  {
    const FileLock first(lock_path, false, "d.csv");
    CHECK(fs::exists(lock_path));
    CHECK_THROWS(FileLock(lock_path, false, "d.csv"), std::runtime_error);
    CHECK_THROWS_WITH(FileLock(lock_path, false, "d.csv"),
                      "d.csv is being written by another run (it holds " + lock_path.string());
  }
  CHECK(!fs::exists(lock_path));  // removed on release
  {
    const FileLock again(lock_path, false, "d.csv");  // free again
  }
  // A lock file without a holder (left by a killed run) does not block.
  std::ofstream(lock_path) << "";
  { const FileLock stale(lock_path, false, "d.csv"); }
}

void lock_of_a_killed_process_is_released(const fs::path& dir) {
  const fs::path lock_path = dir / "k.csv.lock";
  int ready[2];
  CHECK(::pipe(ready) == 0);
  const pid_t child = ::fork();
  if (child == 0) {
    FileLock held(lock_path, false, "k.csv");
    const char byte = 1;
    (void)!::write(ready[1], &byte, 1);
    ::pause();  // until killed: the lock file stays, its lock goes with the process
    ::_exit(0);
  }
  char byte = 0;
  CHECK(::read(ready[0], &byte, 1) == 1);
  CHECK_THROWS_WITH(FileLock(lock_path, false, "k.csv"), "k.csv is being written by another run");
  ::kill(child, SIGKILL);
  int status = 0;
  ::waitpid(child, &status, 0);
  CHECK(fs::exists(lock_path));
  { const FileLock after(lock_path, false, "k.csv"); }
  ::close(ready[0]);
  ::close(ready[1]);
}

}  // namespace

int main() {
  const fs::path dir = make_temp_dir();
  writable_checks(dir);
  output_not_an_input(dir);
  lock_excludes_a_second_run(dir);
  lock_of_a_killed_process_is_released(dir);
  CHECK(entries(dir) == 0);
  fs::remove_all(dir);
  return flextune_test::report();
}
