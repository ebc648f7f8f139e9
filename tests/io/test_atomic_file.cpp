// write_file_atomically replaces a regular file by rename, writes through a symlink to
// its target, writes a FIFO or a device in place, and refuses a folder or a socket; a
// failed write leaves the old file and no temporary file behind.
#include <flextune/io/atomic_file.hpp>

#include "check.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

namespace fs = std::filesystem;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

void put(const fs::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
}

struct stat lstat_of(const fs::path& p) {
  struct stat st {};
  if (::lstat(p.c_str(), &st) != 0) st.st_mode = 0;
  return st;
}

// Names in a folder, to see that no temporary file is left behind.
std::size_t entries(const fs::path& dir) {
  std::size_t n = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++n;
  return n;
}

fs::path make_temp_dir() {
  std::string tmpl = (fs::temp_directory_path() / "flextune-io-XXXXXX").string();
  if (::mkdtemp(tmpl.data()) == nullptr) {
    std::perror("mkdtemp");
    std::exit(1);
  }
  return tmpl;
}

void regular_file_replaced_by_rename(const fs::path& dir) {
  const fs::path file = dir / "result.csv";
  put(file, "old\n");
  ::chmod(file.c_str(), 0600);
  const ino_t before = lstat_of(file).st_ino;
  // A reader that opened the old file keeps reading the old content: the new one arrived
  // by rename, not by truncating the file in place.
  const int old_fd = ::open(file.c_str(), O_RDONLY);
  flextune::io::write_file_atomically(file, "new content\n");
  const struct stat after = lstat_of(file);
  CHECK(S_ISREG(after.st_mode));
  CHECK(after.st_ino != before);
  CHECK(slurp(file) == "new content\n");
  char buf[16] = {};
  CHECK(::read(old_fd, buf, sizeof buf) == 4);
  CHECK(std::string(buf, 4) == "old\n");
  ::close(old_fd);
  // The file keeps its permissions (a private file stays private).
  CHECK((after.st_mode & 07777) == 0600);
  CHECK(entries(dir) == 1);
  // A new file is created readable like any other.
  const fs::path fresh = dir / "fresh.csv";
  flextune::io::write_file_atomically(fresh, "x\n");
  CHECK((lstat_of(fresh).st_mode & 07777) == 0644);
  fs::remove(file);
  fs::remove(fresh);
}

// A replaced file keeps its owner and group where we may give them: as root (CI runs as
// root), a file of user nobody's stays nobody's (root compacting a user's archive had
// taken it over). Not root: fchown to another user is not ours to do, nothing to check.
void owner_kept_when_root(const fs::path& dir) {
  if (::geteuid() != 0) {
    std::printf("owner_kept_when_root: not root, not checked\n");
    return;
  }
  const fs::path file = dir / "owned.csv";
  put(file, "old\n");
  CHECK(::chown(file.c_str(), 65534, 65534) == 0);
  flextune::io::write_file_atomically(file, "new\n");
  const struct stat after = lstat_of(file);
  CHECK(after.st_uid == 65534 && after.st_gid == 65534);
  CHECK(slurp(file) == "new\n");
  fs::remove(file);
}

void symlink_kept_and_target_written(const fs::path& dir) {
  // The link and its target in different folders, the link relative: the temporary file
  // must go beside the target (a rename across folders of one file system works, but
  // one beside the link would replace the link).
  fs::create_directories(dir / "links");
  fs::create_directories(dir / "data");
  const fs::path target = dir / "data" / "model.json";
  put(target, "old\n");
  const fs::path link = dir / "links" / "model.json";
  fs::create_symlink("../data/model.json", link);
  flextune::io::write_file_atomically(link, "through the link\n");
  CHECK(fs::is_symlink(link) && fs::read_symlink(link) == "../data/model.json");
  CHECK(slurp(target) == "through the link\n");
  CHECK(entries(dir / "links") == 1);
  CHECK(entries(dir / "data") == 1);

  // A chain of links ends at the same target.
  const fs::path chain = dir / "links" / "chain.json";
  if (!fs::is_symlink(link)) {  // replaced by a file: restore the link for what follows
    fs::remove(link);
    fs::create_symlink("../data/model.json", link);
  }
  fs::create_symlink(link, chain);
  flextune::io::write_file_atomically(chain, "through two links\n");
  CHECK(fs::is_symlink(chain) && fs::is_symlink(link));
  CHECK(slurp(target) == "through two links\n");

  // A dangling link: its target is created, the link stays.
  const fs::path dangling = dir / "links" / "later.json";
  fs::create_symlink("../data/later.json", dangling);
  flextune::io::write_file_atomically(dangling, "created\n");
  CHECK(fs::is_symlink(dangling));
  CHECK(slurp(dir / "data" / "later.json") == "created\n");

  // A loop of links is an error naming the path, not a hang.
  fs::create_symlink("loop_b", dir / "links" / "loop_a");
  fs::create_symlink("loop_a", dir / "links" / "loop_b");
  CHECK_THROWS_WITH(flextune::io::write_file_atomically(dir / "links" / "loop_a", "x"),
                    (dir / "links" / "loop_a").string());
  CHECK(fs::is_symlink(dir / "links" / "loop_a"));
  fs::remove_all(dir / "links");
  fs::remove_all(dir / "data");
}

void fifo_written_in_place(const fs::path& dir) {
  const fs::path fifo = dir / "pipe";
  CHECK(::mkfifo(fifo.c_str(), 0644) == 0);
  // The read end is opened first (non-blocking), so the writer's open does not wait for
  // a reader, and the content (far below the pipe's 64 KiB) is buffered until read.
  const int reader = ::open(fifo.c_str(), O_RDONLY | O_NONBLOCK);
  CHECK(reader >= 0);
  flextune::io::write_file_atomically(fifo, "into the pipe\n");
  char buf[64] = {};
  const ssize_t got = ::read(reader, buf, sizeof buf);
  CHECK(got == 14);
  CHECK(std::string(buf, got > 0 ? static_cast<std::size_t>(got) : 0) == "into the pipe\n");
  ::close(reader);
  CHECK(S_ISFIFO(lstat_of(fifo).st_mode));
  CHECK(entries(dir) == 1);
  fs::remove(fifo);
}

// Returns true when the device in the temporary folder survived (so /dev/null may be
// tried: a writer that renames over devices must never reach the system's /dev/null).
bool device_written_in_place(const fs::path& dir) {
  const fs::path dev = dir / "null";
  if (::mknod(dev.c_str(), S_IFCHR | 0666, makedev(1, 3)) != 0) {
    // Creating a device needs CAP_MKNOD; the CI runs as root, where it is required.
    CHECK(::geteuid() != 0);
    std::fprintf(stderr, "mknod: %s (not root): device case not run\n", std::strerror(errno));
    return false;
  }
  flextune::io::write_file_atomically(dev, "discarded\n");
  const struct stat st = lstat_of(dev);
  CHECK(S_ISCHR(st.st_mode));
  CHECK(st.st_rdev == makedev(1, 3));
  CHECK(entries(dir) == 1);
  fs::remove(dev);
  return S_ISCHR(st.st_mode);
}

void dev_null_stays_a_device() {
  flextune::io::write_file_atomically("/dev/null", "discarded\n");
  const struct stat st = lstat_of("/dev/null");
  CHECK(S_ISCHR(st.st_mode));
  CHECK(st.st_rdev == makedev(1, 3));
}

void folder_and_socket_refused(const fs::path& dir) {
  const fs::path folder = dir / "results";
  fs::create_directories(folder);
  CHECK_THROWS_WITH(flextune::io::write_file_atomically(folder, "x"),
                    "cannot write " + folder.string() + ": it is a folder");
  CHECK(fs::is_directory(folder));
  CHECK(entries(dir) == 1);
  fs::remove(folder);

  const fs::path sock_path = dir / "sock";
  const int sock = ::socket(AF_UNIX, SOCK_STREAM, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::strncpy(addr.sun_path, sock_path.c_str(), sizeof addr.sun_path - 1);
  CHECK(::bind(sock, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) == 0);
  CHECK_THROWS_WITH(flextune::io::write_file_atomically(sock_path, "x"),
                    "cannot write " + sock_path.string() + ": it is a socket");
  CHECK(S_ISSOCK(lstat_of(sock_path).st_mode));
  ::close(sock);
  fs::remove(sock_path);
}

void failed_write_keeps_old_file(const fs::path& dir) {
  const fs::path file = dir / "keep.csv";
  put(file, "old\n");
  // A file size limit makes write() fail with EFBIG once the temporary file reaches it,
  // as a full disk would (SIGXFSZ ignored, so the write returns the error).
  struct rlimit saved {};
  ::getrlimit(RLIMIT_FSIZE, &saved);
  const auto old_handler = ::signal(SIGXFSZ, SIG_IGN);
  struct rlimit small = saved;
  small.rlim_cur = 100;
  CHECK(::setrlimit(RLIMIT_FSIZE, &small) == 0);
  std::string message;
  try {
    flextune::io::write_file_atomically(file, std::string(1000, 'x'));
  } catch (const std::runtime_error& e) {
    message = e.what();
  }
  ::setrlimit(RLIMIT_FSIZE, &saved);
  ::signal(SIGXFSZ, old_handler);
  CHECK(message.find("cannot write " + file.string()) != std::string::npos);
  CHECK(message.find(std::strerror(EFBIG)) != std::string::npos);
  CHECK(slurp(file) == "old\n");
  CHECK(entries(dir) == 1);  // no temporary file left
  fs::remove(file);
}

void missing_folder_and_empty_path(const fs::path& dir) {
  const fs::path missing = dir / "no_such_folder" / "out.csv";
  CHECK_THROWS(flextune::io::write_file_atomically(missing, "x"), std::runtime_error);
  CHECK_THROWS_WITH(flextune::io::write_file_atomically(missing, "x"), missing.string());
  CHECK_THROWS(flextune::io::write_file_atomically("", "x"), std::invalid_argument);
  CHECK(entries(dir) == 0);
}

}  // namespace

int main() {
  const fs::path dir = make_temp_dir();
  regular_file_replaced_by_rename(dir);
  owner_kept_when_root(dir);
  symlink_kept_and_target_written(dir);
  fifo_written_in_place(dir);
  if (device_written_in_place(dir)) dev_null_stays_a_device();
  folder_and_socket_refused(dir);
  failed_write_keeps_old_file(dir);
  missing_folder_and_empty_path(dir);
  fs::remove_all(dir);
  return flextune_test::report();
}
