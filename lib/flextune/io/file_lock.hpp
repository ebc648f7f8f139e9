// An exclusive advisory lock between processes (flock(2) on a lock file), so that two
// runs writing the same output notice each other instead of overwriting each other's
// work. The kernel drops the lock when its holder exits, however it exits: a lock file
// left behind by a killed run holds no lock and blocks no one.
#pragma once

#include <filesystem>
#include <string>

namespace flextune::io {

class FileLock {
 public:
  /// Takes the lock on `lock_path`, creating the file if needed. When another holder
  /// (another process, or another FileLock in this one) has it: with `wait`, blocks until
  /// it is released; without, throws std::runtime_error "<what> is being written by
  /// another run (it holds <lock_path>)...". Also std::runtime_error when the lock file
  /// cannot be created, naming it and the reason.
  FileLock(std::filesystem::path lock_path, bool wait, const std::string& what);
  /// Removes the lock file, then releases the lock.
  ~FileLock();
  FileLock(FileLock&& other) noexcept;
  FileLock& operator=(FileLock&&) = delete;
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;

  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  int fd_ = -1;
};

}  // namespace flextune::io
