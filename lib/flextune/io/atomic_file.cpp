#include <flextune/io/atomic_file.hpp>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

namespace flextune::io {

namespace {

// The kernel's own limit on links followed in one lookup (Linux MAXSYMLINKS).
constexpr int kMaxSymlinkHops = 40;

std::string os_error(int err) {
  return std::strerror(err);
}

// Writes all of `content` to `fd`; returns 0 or the errno of the failed write.
int write_all(int fd, std::string_view content) {
  const char* p = content.data();
  std::size_t left = content.size();
  while (left > 0) {
    const ssize_t written = ::write(fd, p, left);
    if (written < 0) {
      if (errno == EINTR) continue;
      return errno;
    }
    p += written;
    left -= static_cast<std::size_t>(written);
  }
  return 0;
}

// "<path>" or "<path> (a link to <target>)", for messages.
std::string describe(const std::filesystem::path& path, const std::filesystem::path& target) {
  return target == path ? path.string() : path.string() + " (a link to " + target.string() + ")";
}

// Why a non-regular file cannot be written in place, or empty when it can.
std::string refusal(mode_t mode) {
  if (S_ISDIR(mode)) return "it is a folder";
  if (S_ISSOCK(mode)) return "it is a socket";
  return {};
}

// A FIFO or a device: opened for writing as the shell's `>` would, without creating,
// renaming or removing anything.
void write_in_place(const std::string& name, const std::filesystem::path& target,
                    std::string_view content) {
  const int fd = ::open(target.c_str(), O_WRONLY | O_NOCTTY | O_CLOEXEC);
  if (fd < 0) throw std::runtime_error("cannot write " + name + ": " + os_error(errno));
  const int err = write_all(fd, content);
  if (::close(fd) != 0 && err == 0) {
    throw std::runtime_error("cannot write " + name + ": " + os_error(errno));
  }
  if (err != 0) throw std::runtime_error("cannot write " + name + ": " + os_error(err));
}

}  // namespace

std::filesystem::path write_target(const std::filesystem::path& path) {
  std::filesystem::path p = path;
  for (int hop = 0; hop <= kMaxSymlinkHops; ++hop) {
    struct stat st {};
    if (::lstat(p.c_str(), &st) != 0 || !S_ISLNK(st.st_mode)) return p;
    std::error_code ec;
    const std::filesystem::path link = std::filesystem::read_symlink(p, ec);
    if (ec) throw std::runtime_error("cannot write " + path.string() + ": " + ec.message());
    p = link.is_absolute() ? link : p.parent_path() / link;
  }
  throw std::runtime_error("cannot write " + path.string() + ": " + os_error(ELOOP));
}

void write_file_atomically(const std::filesystem::path& path, std::string_view content) {
  if (path.empty()) throw std::invalid_argument("cannot write a file with an empty name");
  const std::filesystem::path target = write_target(path);
  const std::string name = describe(path, target);
  struct stat st {};
  const bool exists = ::stat(target.c_str(), &st) == 0;
  if (exists && !S_ISREG(st.st_mode)) {
    if (const std::string why = refusal(st.st_mode); !why.empty()) {
      throw std::runtime_error("cannot write " + name + ": " + why);
    }
    write_in_place(name, target, content);
    return;
  }

  const std::filesystem::path folder =
      target.has_parent_path() ? target.parent_path() : std::filesystem::path(".");
  // Appended piecewise: `"." + std::string` trips GCC 12's false -Wrestrict (PR 105329).
  std::string tmp_name = ".";
  tmp_name += target.filename().string();
  tmp_name += ".tmpXXXXXX";
  std::string tmpl = (folder / tmp_name).string();
  const int fd = mkstemp(tmpl.data());
  if (fd < 0) {
    throw std::runtime_error("cannot create a temporary file beside " + name + ": " +
                             os_error(errno));
  }
  const auto fail = [&](int err, const std::string& what) {
    ::unlink(tmpl.c_str());
    throw std::runtime_error(what + name + ": " + os_error(err));
  };
  if (const int err = write_all(fd, content); err != 0) {
    ::close(fd);
    fail(err, "cannot write ");
  }
  // mkstemp creates 0600; a replaced file keeps its permissions, a new one is readable
  // like any other. A replaced file keeps its owner and group too where we may give them
  // (root, or a group of ours): root compacting a user's archive had left it root's, and
  // its owner locked out (hostile review). Elsewhere fchown fails and the file is ours, as
  // any file we write is.
  if (exists && (st.st_uid != ::geteuid() || st.st_gid != ::getegid())) {
    (void)::fchown(fd, st.st_uid, st.st_gid);
  }
  ::fchmod(fd, exists ? (st.st_mode & 07777) : 0644);
  if (::fsync(fd) != 0) {
    const int err = errno;
    ::close(fd);
    fail(err, "cannot write ");
  }
  if (::close(fd) != 0) fail(errno, "cannot write ");
  if (std::rename(tmpl.c_str(), target.c_str()) != 0) fail(errno, "cannot rename into ");
}

void check_writable(const std::filesystem::path& path, const std::string& what) {
  if (path.empty()) {
    throw std::invalid_argument(what + ": empty file name (a file to write is wanted)");
  }
  std::filesystem::path target;
  try {
    target = write_target(path);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(what + ": " + e.what());
  }
  const std::string head = what + ": cannot write " + describe(path, target) + ": ";
  struct stat st {};
  if (::stat(target.c_str(), &st) == 0) {
    if (const std::string why = refusal(st.st_mode); !why.empty()) {
      throw std::runtime_error(head + why);
    }
    if (::faccessat(AT_FDCWD, target.c_str(), W_OK, AT_EACCESS) != 0) {
      throw std::runtime_error(head + os_error(errno));
    }
    if (!S_ISREG(st.st_mode)) return;  // a FIFO or device is written in place
  }
  const std::filesystem::path folder =
      target.has_parent_path() ? target.parent_path() : std::filesystem::path(".");
  struct stat fst {};
  if (::stat(folder.c_str(), &fst) != 0) {
    throw std::runtime_error(head + "folder " + folder.string() +
                             (errno == ENOENT ? " does not exist" : ": " + os_error(errno)));
  }
  if (!S_ISDIR(fst.st_mode)) throw std::runtime_error(head + folder.string() + " is not a folder");
  if (::faccessat(AT_FDCWD, folder.c_str(), W_OK | X_OK, AT_EACCESS) != 0) {
    throw std::runtime_error(head + "folder " + folder.string() + ": " + os_error(errno));
  }
}

bool same_file(const std::filesystem::path& a, const std::filesystem::path& b) {
  std::error_code ec;
  const bool a_exists = std::filesystem::exists(a, ec);
  const bool b_exists = std::filesystem::exists(b, ec);
  if (a_exists && b_exists) {
    const bool same = std::filesystem::equivalent(a, b, ec);
    return !ec && same;
  }
  if (a_exists != b_exists) return false;
  // Neither exists yet: the same when they resolve to the same path.
  const auto resolved = [](const std::filesystem::path& p) {
    std::filesystem::path t = p;
    try {
      t = write_target(p);
    } catch (const std::runtime_error&) {
      // a loop of links: compared as written
    }
    std::error_code e;
    const std::filesystem::path absolute = std::filesystem::absolute(t, e).lexically_normal();
    const std::filesystem::path w = std::filesystem::weakly_canonical(absolute, e);
    return e ? absolute : w;
  };
  return resolved(a) == resolved(b);
}

void check_outputs(const std::vector<PathOption>& outputs, const std::vector<PathOption>& inputs) {
  for (std::size_t i = 0; i < outputs.size(); ++i) {
    const PathOption& out = outputs[i];
    if (out.path.empty()) continue;
    for (const PathOption& in : inputs) {
      if (!in.path.empty() && same_file(out.path, in.path)) {
        throw std::invalid_argument(out.option + " " + out.path.string() + " is the same file as " +
                                    in.option + " " + in.path.string() +
                                    ": an output must not overwrite an input");
      }
    }
    for (std::size_t j = 0; j < i; ++j) {
      if (!outputs[j].path.empty() && same_file(out.path, outputs[j].path)) {
        throw std::invalid_argument(out.option + " " + out.path.string() + " is the same file as " +
                                    outputs[j].option + " " + outputs[j].path.string() +
                                    ": each output needs a file of its own");
      }
    }
  }
  for (const PathOption& out : outputs) {
    if (!out.path.empty()) check_writable(out.path, out.option);
  }
}

std::string read_file(const std::filesystem::path& path) {
  // A file that is not there is the user's input naming the wrong file (bad input); one
  // that is there but cannot be opened is a failure of the machine.
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    throw std::invalid_argument("cannot open " + path.string() + ": no such file");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open " + path.string());
  std::ostringstream out;
  out << in.rdbuf();
  if (in.bad()) throw std::runtime_error("cannot read " + path.string());
  return out.str();
}

}  // namespace flextune::io
