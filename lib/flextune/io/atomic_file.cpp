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

void write_file_atomically(const std::filesystem::path& path, std::string_view content) {
  const std::filesystem::path folder =
      path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
  // Appended piecewise: `"." + std::string` trips GCC 12's false -Wrestrict (PR 105329).
  std::string name = ".";
  name += path.filename().string();
  name += ".tmpXXXXXX";
  std::string tmpl = (folder / name).string();
  const int fd = mkstemp(tmpl.data());
  if (fd < 0) {
    throw std::runtime_error("cannot create a temporary file beside " + path.string() + ": " +
                             std::strerror(errno));
  }
  const char* p = content.data();
  std::size_t left = content.size();
  while (left > 0) {
    const ssize_t written = ::write(fd, p, left);
    if (written < 0) {
      if (errno == EINTR) continue;
      const std::string why = std::strerror(errno);
      ::close(fd);
      ::unlink(tmpl.c_str());
      throw std::runtime_error("cannot write " + path.string() + ": " + why);
    }
    p += written;
    left -= static_cast<std::size_t>(written);
  }
  // mkstemp creates 0600; a result file should be readable like any other.
  ::fchmod(fd, 0644);
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    const std::string why = std::strerror(errno);
    ::unlink(tmpl.c_str());
    throw std::runtime_error("cannot write " + path.string() + ": " + why);
  }
  if (std::rename(tmpl.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    ::unlink(tmpl.c_str());
    throw std::runtime_error("cannot rename into " + path.string() + ": " + why);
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
