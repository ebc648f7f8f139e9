#include <flextune/io/file_lock.hpp>

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <utility>

namespace flextune::io {

FileLock::FileLock(std::filesystem::path lock_path, bool wait, const std::string& what)
    : path_(std::move(lock_path)) {
  while (true) {
    const int fd = ::open(path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) {
      throw std::runtime_error("cannot create the lock file " + path_.string() + ": " +
                               std::strerror(errno));
    }
    int rc = 0;
    do {
      rc = ::flock(fd, LOCK_EX | (wait ? 0 : LOCK_NB));
    } while (rc != 0 && errno == EINTR);
    if (rc != 0) {
      const int err = errno;
      ::close(fd);
      if (err == EWOULDBLOCK) {
        throw std::runtime_error(what + " is being written by another run (it holds " +
                                 path_.string() +
                                 "); wait for it to finish, or write to another file");
      }
      throw std::runtime_error("cannot lock " + path_.string() + ": " + std::strerror(err));
    }
    // The previous holder removes the file before releasing it; if that happened between
    // our open and our lock, we hold a lock on a file no one else can see: start again.
    struct stat held {
    }, named{};
    if (::fstat(fd, &held) == 0 && ::stat(path_.c_str(), &named) == 0 &&
        held.st_dev == named.st_dev && held.st_ino == named.st_ino) {
      fd_ = fd;
      return;
    }
    ::close(fd);
  }
}

FileLock::FileLock(FileLock&& other) noexcept
    : path_(std::move(other.path_)), fd_(std::exchange(other.fd_, -1)) {}

FileLock::~FileLock() {
  if (fd_ < 0) return;
  // Removed while still held, so that no one can lock this file after we release it
  // while a newcomer locks a fresh one (see the constructor's check).
  ::unlink(path_.c_str());
  ::close(fd_);
}

}  // namespace flextune::io
