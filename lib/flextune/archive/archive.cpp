#include <flextune/archive/archive.hpp>
#include <flextune/archive/bytes.hpp>
#include <flextune/archive/run_result.hpp>
#include <flextune/io/atomic_file.hpp>
#include <flextune/util/fnv1a.hpp>

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <thread>
#include <unordered_set>

namespace flextune::archive {

using namespace std::chrono_literals;

namespace {

constexpr char kFileMagic[8] = {'F', 'T', 'A', 'R', 'C', 'H', 'V', '1'};
constexpr std::uint32_t kFormatVersion = 1;
constexpr std::size_t kHeaderBytes = 16;
constexpr std::uint32_t kRecordMagic = 0x43525446;  // "FTRC"
constexpr std::size_t kRecordHeaderBytes = 16;
// No record comes near this (a key and a result are a few hundred bytes); a length
// beyond it is a corrupt length, not a record to wait for.
constexpr std::uint32_t kMaxPayloadBytes = 1u << 20;

std::string header_bytes() {
  ByteWriter w;
  w.bytes().append(kFileMagic, sizeof kFileMagic);
  w.u32(kFormatVersion);
  w.u32(0);
  return std::move(w.bytes());
}

std::string framed(std::string_view key, std::string_view result) {
  ByteWriter payload;
  payload.text(key);
  payload.bytes().append(result);
  ByteWriter w;
  w.u32(kRecordMagic);
  w.u32(static_cast<std::uint32_t>(payload.bytes().size()));
  w.u64(util::fnv1a_64(payload.bytes()));
  w.bytes().append(payload.bytes());
  return std::move(w.bytes());
}

std::uint32_t get_u32(const char* p) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i)
    v |= static_cast<std::uint32_t>(static_cast<unsigned char>(p[i])) << (8 * i);
  return v;
}

std::uint64_t get_u64(const char* p) {
  return get_u32(p) | (static_cast<std::uint64_t>(get_u32(p + 4)) << 32);
}

// A whole record at buf[pos], its checksum right and its content a key and a result:
// its key and result bytes; else nothing. A record whose frame and checksum hold but whose
// key or result this build cannot decode (written by another flextune version) is a
// record all the same, `decoded` false: never used, but kept by a compaction.
struct Parsed {
  std::string_view key, result;
  std::string_view frame;  ///< the whole record as it is in the file
  std::size_t size = 0;    ///< framed size
  bool decoded = true;
};
// The bytes a scan of damaged data may hash. Resynchronising after damage tries every
// offset holding the magic, and each candidate's claimed length is hashed: a file of
// magics claiming 128 KiB each (a hostile file; random damage hardly ever does this)
// cost 4.8 s to list at 0.5 MiB and would take hours at the 64 MiB cap. With a budget of
// a few times the bytes scanned, a scan is linear; when it is spent, the rest is left
// unread as a torn tail (its records unused, never misread).
struct ScanBudget {
  std::size_t bytes;
  bool spent = false;
};
ScanBudget scan_budget(std::size_t scanned_bytes) {
  return {8 * scanned_bytes + (std::size_t{1} << 20)};
}

std::optional<Parsed> record_at(std::string_view buf, std::size_t pos,
                                ScanBudget* budget = nullptr) {
  if (buf.size() - pos < kRecordHeaderBytes) return std::nullopt;
  const char* p = buf.data() + pos;
  if (get_u32(p) != kRecordMagic) return std::nullopt;
  const std::uint32_t len = get_u32(p + 4);
  if (len > kMaxPayloadBytes || buf.size() - pos - kRecordHeaderBytes < len) return std::nullopt;
  if (budget != nullptr) {
    if (len > budget->bytes) {
      budget->spent = true;
      return std::nullopt;
    }
    budget->bytes -= len;
  }
  const std::string_view payload = buf.substr(pos + kRecordHeaderBytes, len);
  if (util::fnv1a_64(payload) != get_u64(p + 8)) return std::nullopt;
  if (payload.size() < 4) return std::nullopt;
  const std::uint32_t key_len = get_u32(payload.data());
  if (payload.size() - 4 < key_len) return std::nullopt;
  Parsed r{payload.substr(4, key_len), payload.substr(4 + key_len),
           buf.substr(pos, kRecordHeaderBytes + len), kRecordHeaderBytes + len};
  try {  // a record that checks but does not decode is not used
    (void)RunKey::from_bytes(r.key);
    (void)result_from_bytes(r.result);
  } catch (const std::exception&) {
    r.decoded = false;
  }
  return r;
}

// The next offset after `from` where a valid record starts, or npos.
// (npos too once `budget` is spent.)
std::size_t next_record(std::string_view buf, std::size_t from, ScanBudget& budget) {
  for (std::size_t q = from; q + kRecordHeaderBytes <= buf.size() && !budget.spent; ++q) {
    if (get_u32(buf.data() + q) == kRecordMagic && record_at(buf, q, &budget)) return q;
  }
  return std::string_view::npos;
}

std::string read_range(int fd, std::uint64_t from, std::uint64_t to, const std::string& path) {
  std::string buf(static_cast<std::size_t>(to - from), '\0');
  std::size_t done = 0;
  while (done < buf.size()) {
    const ssize_t n =
        ::pread(fd, buf.data() + done, buf.size() - done, static_cast<off_t>(from + done));
    if (n < 0 && errno == EINTR) continue;
    if (n < 0)
      throw std::runtime_error("cannot read the archive " + path + ": " + std::strerror(errno));
    if (n == 0) break;  // shrank meanwhile: parse what there is
    done += static_cast<std::size_t>(n);
  }
  buf.resize(done);
  return buf;
}

std::uint64_t size_of(int fd) {
  struct stat st {};
  if (::fstat(fd, &st) != 0) return 0;
  return static_cast<std::uint64_t>(st.st_size);
}

bool same_inode(int fd, const std::filesystem::path& path) {
  struct stat held {
  }, named{};
  return ::fstat(fd, &held) == 0 && ::stat(path.c_str(), &named) == 0 &&
         held.st_dev == named.st_dev && held.st_ino == named.st_ino;
}

}  // namespace

std::filesystem::path lock_path(const std::filesystem::path& p) {
  // The archive's own name, not a link's: two runs that reach one archive through a link
  // and through its name took "<link>.lock" and "<name>.lock", and did not exclude each
  // other (hostile review). weakly_canonical resolves the links of the part that exists.
  std::error_code error;
  std::filesystem::path target = std::filesystem::weakly_canonical(p, error);
  if (error) target = p;
  return target.string() + ".lock";
}

// The writers' lock: flock(2) on "<archive>.lock", a file that is created once and stays.
// Not io::FileLock, which removes its file at every release and so costs an open, a
// create, two stats and an unlink per lock (each system call several microseconds here,
// at every append), and guards against a stale file that this lock cannot have: it
// holds nothing. Removing the lock file while writers run would let two of them hold
// locks on different files; even then no record is lost (each batch is one O_APPEND
// write), only a duplicate may be kept, or a compaction may drop the other's last batch.
class Archive::WriteLock {
 public:
  explicit WriteLock(Archive& a) : a_(a) {
    const std::filesystem::path path = lock_path(a_.options_.path);
    if (a_.lock_fd_ < 0) {
      a_.lock_fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
      if (a_.lock_fd_ < 0) {
        throw std::runtime_error("cannot create the archive's lock file " + path.string() + ": " +
                                 std::strerror(errno));
      }
    }
    // Tried without blocking first, for kLockNoticeDelayMs, so that a holder that does not
    // let go is reported before the write waits for it. The pauses start at 20 µs and
    // double up to 1 ms: an append holds the lock for tens of microseconds, so a writer
    // behind another's append goes on about as soon as a blocking lock would have let it.
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::milliseconds(kLockNoticeDelayMs);
    for (auto pause = std::chrono::microseconds(20);; pause = std::min(2 * pause, 1000us)) {
      if (lock(LOCK_EX | LOCK_NB, path)) return;
      if (std::chrono::steady_clock::now() >= deadline) break;
      std::this_thread::sleep_for(pause);
    }
    if (a_.options_.on_lock_wait) {
      a_.options_.on_lock_wait("waiting for the archive " + a_.options_.path.string() +
                               ": another run has held its lock " + path.string() + " for " +
                               std::to_string(kLockNoticeDelayMs / 1000) +
                               " s (a run stopped with Ctrl-Z holds it until it goes on or ends)");
    }
    lock(LOCK_EX, path);
  }
  ~WriteLock() { ::flock(a_.lock_fd_, LOCK_UN); }
  WriteLock(const WriteLock&) = delete;
  WriteLock& operator=(const WriteLock&) = delete;

 private:
  // flock with `operation`; false when LOCK_NB finds it held, throws on any other failure.
  bool lock(int operation, const std::filesystem::path& path) {
    int rc = 0;
    do {
      rc = ::flock(a_.lock_fd_, operation);
    } while (rc != 0 && errno == EINTR);
    if (rc == 0) return true;
    if (errno == EWOULDBLOCK && (operation & LOCK_NB) != 0) return false;
    throw std::runtime_error("cannot lock " + path.string() + ": " + std::strerror(errno));
  }

  Archive& a_;
};

void ArchiveOptions::validate() const {
  if (path.empty()) throw std::invalid_argument("archive: empty path");
  // An archive's lock file is never an archive: written to as one, it would be replaced,
  // and two writers of its archive would lock different files (hostile review).
  if (const std::string name = path.filename().string();
      name.size() >= 5 && name.compare(name.size() - 5, 5, ".lock") == 0) {
    throw std::invalid_argument("archive: " + path.string() +
                                " ends in '.lock', the name of an archive's lock file "
                                "(<archive>.lock): name the archive itself");
  }
  if (max_bytes < kMinMaxBytes || max_bytes > (1ull << 40)) {
    throw std::invalid_argument("archive: max_bytes = " + std::to_string(max_bytes) +
                                ": must be in [" + std::to_string(kMinMaxBytes) + ", 2^40]");
  }
}

std::filesystem::path default_archive_path() {
  std::filesystem::path base;
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg != nullptr && *xdg != '\0') {
    base = std::filesystem::path(xdg) / "flextune";
  } else if (const char* home = std::getenv("HOME"); home != nullptr && *home != '\0') {
    base = std::filesystem::path(home) / ".cache" / "flextune";
  } else {
    base = ".flextune-cache";
  }
  return base / "archive" / "oracle-runs.ftarc";
}

std::optional<std::filesystem::path> choose_archive_path(
    const std::optional<std::filesystem::path>& option, bool disabled) {
  if (disabled) return std::nullopt;
  if (option) return option;
  if (const char* env = std::getenv("FLEXTUNE_ARCHIVE"); env != nullptr && *env != '\0') {
    // "off" in any case, spaces around it allowed: FLEXTUNE_ARCHIVE=OFF made an archive
    // named OFF in the working folder.
    std::string word(env);
    word.erase(0, word.find_first_not_of(" \t"));
    word.erase(word.find_last_not_of(" \t") + 1);
    std::transform(word.begin(), word.end(), word.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (word == "off") return std::nullopt;
    return std::filesystem::path(env);
  }
  return default_archive_path();
}

Archive::Archive(ArchiveOptions options) : options_(std::move(options)) {
  options_.validate();
  std::error_code ec;
  const bool present = std::filesystem::exists(options_.path, ec);
  if (options_.read_only && !present) return;  // an empty archive, not created
  if (present && !std::filesystem::is_regular_file(options_.path, ec)) {
    throw std::invalid_argument(options_.path.string() +
                                " is not a flextune archive (not a regular file)");
  }
  if (!present && !options_.read_only) {
    const std::filesystem::path folder =
        options_.path.has_parent_path() ? options_.path.parent_path() : ".";
    if (options_.path != default_archive_path() && !std::filesystem::is_directory(folder, ec)) {
      throw std::runtime_error("cannot create the archive " + options_.path.string() + ": folder " +
                               folder.string() + " does not exist");
    }
  }
  // A file that is there is checked before anything is written beside it (the lock file):
  // one that is not an archive is refused and left alone, with nothing next to it.
  const bool empty = present && std::filesystem::file_size(options_.path, ec) == 0;
  // An empty file is an archive with no records, as a writer adopts it (it writes the
  // header there): listed so too, not refused (it was "not a flextune archive" to `list`
  // and an archive to `clear` and `tune`).
  if (options_.read_only && empty) {
    empty_file_ = true;
    return;
  }
  if (!options_.read_only && (!present || empty)) {
    // The default's folder is ours to make; a path the user gave must have its folder.
    if (options_.path == default_archive_path()) {
      std::filesystem::create_directories(options_.path.parent_path(), ec);
    }
    const WriteLock lock(*this);
    if (!std::filesystem::exists(options_.path, ec) ||
        std::filesystem::file_size(options_.path, ec) == 0) {
      io::write_file_atomically(options_.path, header_bytes());
    }
  }
  open_file();
  std::lock_guard<std::mutex> guard(write_mutex_);
  load_from(kHeaderBytes);
}

Archive::~Archive() {
  if (fd_ >= 0) ::close(fd_);
  if (lock_fd_ >= 0) ::close(lock_fd_);
}

void Archive::open_file() {
  const std::string p = options_.path.string();
  const int fd = ::open(options_.path.c_str(),
                        (options_.read_only ? O_RDONLY : (O_RDWR | O_APPEND)) | O_CLOEXEC);
  if (fd < 0)
    throw std::runtime_error("cannot open the archive " + p + ": " + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    throw std::invalid_argument(p + " is not a flextune archive (not a regular file)");
  }
  const std::string head = read_range(fd, 0, kHeaderBytes, p);
  if (head.size() < sizeof kFileMagic ||
      std::memcmp(head.data(), kFileMagic, sizeof kFileMagic) != 0) {
    ::close(fd);
    throw std::invalid_argument(p +
                                " is not a flextune archive (it does not start with 'FTARCHV1'); "
                                "left as it is: give --archive another path");
  }
  if (head.size() < kHeaderBytes) {
    ::close(fd);
    throw std::invalid_argument(p + ": a damaged flextune archive (its " +
                                std::to_string(kHeaderBytes) + "-byte header is cut at " +
                                std::to_string(head.size()) +
                                " bytes); left as it is: give --archive another path");
  }
  if (const std::uint32_t v = get_u32(head.data() + 8); v != kFormatVersion) {
    ::close(fd);
    throw std::invalid_argument(p + ": archive format version " + std::to_string(v) +
                                ", this flextune reads version " + std::to_string(kFormatVersion));
  }
  if (fd_ >= 0) ::close(fd_);
  fd_ = fd;
}

void Archive::load_from(std::uint64_t offset) {
  const std::uint64_t size = size_of(fd_);
  const std::string buf =
      size > offset ? read_range(fd_, offset, size, options_.path.string()) : std::string();
  std::vector<Parsed> found;
  long corrupt = 0, foreign = 0;
  std::size_t pos = 0;
  ScanBudget budget = scan_budget(buf.size());
  while (pos < buf.size() && !budget.spent) {
    if (auto r = record_at(buf, pos, &budget)) {
      if (r->decoded) {
        found.push_back(*r);
      } else {
        ++foreign;
      }
      pos += r->size;
      continue;
    }
    // Not a whole valid record here: either damage with records after it (skipped and
    // counted), or the end (a torn last write, or one still being written: parsed again
    // from here next time).
    const std::size_t q = next_record(buf, pos + 1, budget);
    if (q == std::string_view::npos) break;
    ++corrupt;
    pos = q;
  }
  std::unique_lock<std::shared_mutex> lock(index_mutex_);
  for (const Parsed& r : found) {
    auto [it, added] = index_.try_emplace(std::string(r.key));
    if (added) {
      it->second = Entry{std::string(r.result), next_sequence_++};
    } else {
      ++duplicates_;
    }
  }
  corrupt_ += corrupt;
  foreign_ += foreign;
  loaded_offset_ = offset + pos;
  torn_ = buf.size() - pos;
  scan_stopped_ = budget.spent;
  file_bytes_ = std::max<std::uint64_t>(size, offset + buf.size());
}

bool Archive::replaced_on_disk() const {
  return !same_inode(fd_, options_.path);
}

void Archive::reload() {
  std::error_code ec;
  if (!std::filesystem::exists(options_.path, ec)) {
    io::write_file_atomically(options_.path, header_bytes());  // removed meanwhile
  }
  open_file();
  {
    std::unique_lock<std::shared_mutex> lock(index_mutex_);
    index_.clear();
    corrupt_ = 0;
    foreign_ = 0;
    duplicates_ = 0;
    next_sequence_ = 0;
  }
  load_from(kHeaderBytes);
}

void Archive::refresh() {
  if (fd_ < 0) return;
  std::lock_guard<std::mutex> guard(write_mutex_);
  if (!options_.read_only && replaced_on_disk()) {
    reload();
  } else {
    load_from(loaded_offset_);
  }
}

void Archive::add_all(const std::vector<std::pair<std::string, sim::SimulationResult>>& all) {
  if (options_.read_only) throw std::logic_error("archive opened read-only");
  // A run stopped by its wall-clock limit says how fast this machine was, not what the
  // closed loop does: it is not kept, so a rerun (with a longer limit) runs it again.
  std::vector<std::pair<std::string, sim::SimulationResult>> runs;
  for (const auto& r : all) {
    if (!r.second.failed) runs.push_back(r);
  }
  if (runs.empty()) return;
  std::lock_guard<std::mutex> guard(write_mutex_);
  const WriteLock lock(*this);
  // Two system calls tell a replaced file (a compaction or clear by another process) and
  // one that others appended to; each call costs microseconds, a good part of an append.
  struct stat held {
  }, named{};
  if (::fstat(fd_, &held) != 0 || ::stat(options_.path.c_str(), &named) != 0 ||
      held.st_dev != named.st_dev || held.st_ino != named.st_ino) {
    reload();
  } else if (static_cast<std::uint64_t>(held.st_size) != file_bytes_) {
    load_from(loaded_offset_);  // what the others appended meanwhile
  }
  std::string buffer;
  std::vector<std::pair<const std::string*, std::string>> fresh;  // (key, result bytes)
  {
    std::shared_lock<std::shared_mutex> read(index_mutex_);
    std::unordered_set<std::string_view> batch;
    for (const auto& [key, result] : runs) {
      if (index_.count(key) != 0 || !batch.insert(key).second) continue;
      fresh.emplace_back(&key, result_bytes(result));
      buffer += framed(key, fresh.back().second);
    }
  }
  if (buffer.empty()) return;
  if (file_bytes_ + buffer.size() > options_.max_bytes &&
      compact_and_write(buffer, options_.max_bytes / 2)) {
    return;
  }
  // (Also when a compaction could not read the whole file: appended beyond the cap, so
  // that nothing it did not read is lost.)
  std::size_t done = 0;
  while (done < buffer.size()) {
    const ssize_t n = ::write(fd_, buffer.data() + done, buffer.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      throw std::runtime_error("cannot append to the archive " + options_.path.string() + ": " +
                               std::strerror(errno));
    }
    done += static_cast<std::size_t>(n);
  }
  if (torn_ == 0) {
    // Under the lock, after a file of whole records, and O_APPEND: these are our records,
    // at its end (no need to read and check them back).
    std::unique_lock<std::shared_mutex> index(index_mutex_);
    for (auto& [key, result] : fresh) {
      auto [it, added] = index_.try_emplace(*key);
      if (added) it->second = Entry{std::move(result), next_sequence_++};
    }
    file_bytes_ += buffer.size();
    loaded_offset_ = file_bytes_;
  } else {
    load_from(loaded_offset_);
  }
}

bool Archive::compact_and_write(const std::string& incoming, std::uint64_t target_bytes) {
  // Every valid record of the file as it is (we hold the lock), then the new ones.
  const std::string old = read_range(fd_, kHeaderBytes, size_of(fd_), options_.path.string());
  std::vector<Parsed> all;
  ScanBudget budget = scan_budget(old.size());
  for (std::size_t pos = 0; pos < old.size() && !budget.spent;) {
    if (auto r = record_at(old, pos, &budget)) {
      all.push_back(*r);
      pos += r->size;
    } else {
      pos = next_record(old, pos + 1, budget);
      if (pos == std::string_view::npos) break;
    }
  }
  // A scan stopped by its budget has not read the rest, which may hold records (a region
  // of headers claiming the whole file, then the runs: hostile review): rewriting would
  // lose them, so nothing is rewritten.
  if (budget.spent) return false;
  for (std::size_t pos = 0; pos < incoming.size();) {
    auto r = record_at(incoming, pos);
    if (!r) throw std::logic_error("archive: a record built here does not parse");
    all.push_back(*r);
    pos += r->size;
  }
  // Each run's first record (the one lookups use; a duplicate's result is the same), then
  // the newest of those that fill the target (half the cap for a write).
  std::vector<std::size_t> first;
  {
    std::unordered_set<std::string_view> seen;
    for (std::size_t i = 0; i < all.size(); ++i) {
      if (seen.insert(all[i].key).second) first.push_back(i);
    }
  }
  std::uint64_t total = kHeaderBytes;
  std::vector<std::size_t> kept;
  for (auto it = first.rbegin(); it != first.rend(); ++it) {
    if (total + all[*it].size > target_bytes) break;
    total += all[*it].size;
    kept.push_back(*it);
  }
  std::string content = header_bytes();
  content.reserve(total);
  for (auto it = kept.rbegin(); it != kept.rend(); ++it) content += all[*it].frame;
  // Every distinct run not kept, the file's and the incoming alike (counting the file's
  // alone, a batch larger than the cap lost runs that dropped_by_cap() did not count).
  io::write_file_atomically(options_.path, content);
  dropped_ += static_cast<long>(first.size()) - static_cast<long>(kept.size());
  reload();
  return true;
}

void Archive::clear() {
  if (options_.read_only) throw std::logic_error("archive opened read-only");
  std::lock_guard<std::mutex> guard(write_mutex_);
  const WriteLock lock(*this);
  io::write_file_atomically(options_.path, header_bytes());
  reload();
}

CompactReport Archive::compact() {
  if (options_.read_only) throw std::logic_error("archive opened read-only");
  std::lock_guard<std::mutex> guard(write_mutex_);
  const WriteLock lock(*this);
  reload();  // the file as it is now: others may have appended to it or replaced it
  CompactReport r;
  r.bytes_before = file_bytes_;
  r.duplicates_dropped = duplicates_;
  r.damaged_regions_dropped = corrupt_;
  r.torn_bytes_dropped = torn_;
  // Every run kept, also in a file beyond the cap (a larger cap of another program's, or
  // files joined by hand): compacting only shrinks it.
  if (!compact_and_write("", std::max<std::uint64_t>(options_.max_bytes, file_bytes_))) {
    throw std::runtime_error(
        "archive " + options_.path.string() +
        ": not compacted, nothing changed: its scan stopped " + std::to_string(torn_) +
        " bytes before the end (a region of record headers claiming more bytes than a scan "
        "may hash: a damaged or hostile file), and rewriting it would lose what the scan did "
        "not read");
  }
  {
    std::shared_lock<std::shared_mutex> read(index_mutex_);
    r.runs_kept = static_cast<long>(index_.size());
  }
  r.foreign_kept = foreign_;
  r.bytes_after = file_bytes_;
  return r;
}

bool Archive::exists() const {
  return fd_ >= 0 || empty_file_;
}

long Archive::size() const {
  std::shared_lock<std::shared_mutex> lock(index_mutex_);
  return static_cast<long>(index_.size());
}

std::uint64_t Archive::file_bytes() const {
  std::shared_lock<std::shared_mutex> lock(index_mutex_);
  return file_bytes_;
}

long Archive::foreign_records() const {
  std::shared_lock<std::shared_mutex> lock(index_mutex_);
  return foreign_;
}

long Archive::duplicate_records() const {
  std::shared_lock<std::shared_mutex> lock(index_mutex_);
  return duplicates_;
}

bool Archive::scan_stopped() const {
  std::shared_lock<std::shared_mutex> lock(index_mutex_);
  return scan_stopped_;
}

long Archive::corrupt_records() const {
  std::shared_lock<std::shared_mutex> lock(index_mutex_);
  return corrupt_;
}

std::uint64_t Archive::torn_tail_bytes() const {
  std::shared_lock<std::shared_mutex> lock(index_mutex_);
  return torn_;
}

long Archive::dropped_by_cap() const {
  std::shared_lock<std::shared_mutex> lock(index_mutex_);
  return dropped_;
}

std::optional<sim::SimulationResult> Archive::find(std::string_view key_bytes) const {
  std::string result;
  {
    std::shared_lock<std::shared_mutex> lock(index_mutex_);
    // C++20's heterogeneous lookup is not enabled for this map: one copy of the key.
    const auto it = index_.find(std::string(key_bytes));
    if (it == index_.end()) return std::nullopt;
    result = it->second.result;
  }
  return result_from_bytes(result);
}

std::vector<std::pair<RunKey, sim::SimulationResult>> Archive::records() const {
  std::vector<std::pair<long, std::pair<std::string, std::string>>> raw;
  {
    std::shared_lock<std::shared_mutex> lock(index_mutex_);
    raw.reserve(index_.size());
    for (const auto& [key, e] : index_) raw.push_back({e.sequence, {key, e.result}});
  }
  std::sort(raw.begin(), raw.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<std::pair<RunKey, sim::SimulationResult>> out;
  out.reserve(raw.size());
  for (const auto& [seq, kr] : raw) {
    out.emplace_back(RunKey::from_bytes(kr.first), result_from_bytes(kr.second));
  }
  return out;
}

}  // namespace flextune::archive
