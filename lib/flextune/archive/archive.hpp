// The evaluation archive (DESIGN §11, docs/archive.md): every oracle run, keyed by all
// that determines it (archive/run_key.hpp), kept in one file so that an interrupted
// study resumes with no run repeated and a later study on the same plant reuses them.
//
// The file: a 16-byte header ("FTARCHV1", format version), then records appended one
// after another, each
//     u32 magic "FTRC" | u32 payload length | u64 FNV-1a of the payload | payload
// with the payload the key's bytes (length-prefixed) and the result's. Appending is the
// only write but for clear() and the cap's compaction, which replace the whole file
// atomically (io/atomic_file). So a run killed mid-write leaves at worst a torn last
// record, which the length and checksum reveal and loading ignores; a record whose
// checksum fails anywhere is skipped (counted in corrupt_records(), never used), and
// loading resumes at the next record that checks. No fsync: a killed process loses
// nothing it wrote, a power cut may lose the last records (then torn: ignored).
//
// Several processes: every write happens under an exclusive lock on "<path>.lock" (a
// file that stays; archive.cpp says why not io/file_lock's), one write(2) per batch
// with O_APPEND; before writing, a process reads
// what the others appended since it last looked (and reloads the whole file if a
// compaction replaced it). Lookups read the in-memory index only, so an Archive sees
// others' runs from when it opened and from each of its own writes on (refresh() for
// more). Two processes may run one key at once; both records are kept, the first used.
//
// The cap (max_bytes, default 64 MiB, ~160 000 runs of 420 bytes): a write that would
// take the file beyond it first compacts it to its newest runs filling half the cap
// (each run's first record, the one lookups use; duplicates and corrupt records dropped). The
// oldest go because the newest are those a running or interrupted study needs; half, so that
// compaction is rare (its cost, rewriting the file, is spread over the many appends between two).
// The index lives in memory (about twice the file's size), which is what bounds the cap's default.
//
// Thread-safe: lookups share a lock, writes are serialised.
#pragma once

#include <flextune/archive/run_key.hpp>
#include <flextune/sim/simulator.hpp>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <mutex>
#include <optional>
#include <shared_mutex>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

namespace flextune::archive {

/// 64 MiB: see the top of this file.
inline constexpr std::uint64_t kDefaultMaxBytes = 64ull << 20;
/// The smallest cap accepted: room for a hundred records after a compaction.
inline constexpr std::uint64_t kMinMaxBytes = 64ull << 10;
/// How long a writer tries for the lock before ArchiveOptions::on_lock_wait is told: a
/// batch's append holds it for tens of microseconds (docs/archive.md, Cost), so only a
/// compaction of a large archive (rewriting up to half the cap) or a holder that has
/// stopped holds it this long.
inline constexpr int kLockNoticeDelayMs = 1000;

struct ArchiveOptions {
  std::filesystem::path path;
  std::uint64_t max_bytes = kDefaultMaxBytes;  ///< in [kMinMaxBytes, 2^40]
  /// true: only read (list, export); a missing file is an empty archive, not created.
  bool read_only = false;
  /// Called (from the writing thread, at most once per write) when another process has
  /// held the archive's lock for kLockNoticeDelayMs and the write is about to wait for it
  /// with no time limit, with a sentence naming the lock file; the CLI prints it on
  /// stderr, so that a run held up by a stopped one (Ctrl-Z) does not look hung. Empty:
  /// wait silently.
  std::function<void(const std::string&)> on_lock_wait = {};
  /// Throws std::invalid_argument naming the field, its value and the rule.
  void validate() const;
};

/// $XDG_CACHE_HOME/flextune/archive/oracle-runs.ftarc, else under $HOME/.cache, else
/// ./.flextune-cache: the folder the default surrogate's cache uses.
std::filesystem::path default_archive_path();

/// The lock file beside an archive ("<path>.lock", with every symbolic link in the path
/// resolved), which every writer locks: replacing it (an output written over it) would let
/// two writers lock different files, and so would naming it after a link to the archive.
std::filesystem::path lock_path(const std::filesystem::path& archive_path);

/// Which archive a command uses: none with `disabled` (--no-archive); else `option`
/// (--archive PATH); else $FLEXTUNE_ARCHIVE ("off" for none, or a path); else
/// default_archive_path(). The environment variable lets a test suite or a job script
/// keep every command off the user's archive.
std::optional<std::filesystem::path> choose_archive_path(
    const std::optional<std::filesystem::path>& option, bool disabled);

/// What Archive::compact() did.
struct CompactReport {
  long runs_kept = 0, foreign_kept = 0;  ///< runs this build reads; another version's records
  long duplicates_dropped = 0, damaged_regions_dropped = 0;
  std::uint64_t torn_bytes_dropped = 0, bytes_before = 0, bytes_after = 0;
};

class Archive {
 public:
  /// Opens the archive at options.path and loads its index; creates the file (and, for
  /// default_archive_path(), its folder) when missing unless read_only. Throws
  /// std::invalid_argument when the file exists but is not an archive (it is left as
  /// it is), std::runtime_error when it cannot be read or created.
  explicit Archive(ArchiveOptions options);
  ~Archive();
  Archive(const Archive&) = delete;
  Archive& operator=(const Archive&) = delete;

  /// The stored result of exactly this run (every key byte equal), if any.
  std::optional<sim::SimulationResult> find(std::string_view key_bytes) const;
  std::optional<sim::SimulationResult> find(const RunKey& key) const { return find(key.bytes()); }
  /// Stores runs (key bytes, result), in one write; keys already held are skipped, and so
  /// is a run its wall-clock limit stopped (SimulationResult::failed: not a result of the
  /// closed loop).
  void add_all(const std::vector<std::pair<std::string, sim::SimulationResult>>& runs);
  void add(const RunKey& key, const sim::SimulationResult& result) {
    add_all({{key.bytes(), result}});
  }
  /// Reads what other processes appended since this one last read.
  void refresh();
  /// Empties the archive (one atomic replace, under the lock).
  void clear();
  /// Rewrites the file with each valid run once, oldest first (one atomic replace, under
  /// the lock): damaged regions, a torn tail and duplicates go; every run that a lookup
  /// finds stays, also in a file beyond the cap, and so do the records of another flextune
  /// version (foreign_records()). What a damaged write left is then no longer reported at
  /// every open. Throws std::runtime_error, changing nothing, when the scan could not read
  /// the whole file (scan_stopped()): rewriting it would lose what was not read.
  CompactReport compact();

  const std::filesystem::path& path() const { return options_.path; }
  std::uint64_t max_bytes() const { return options_.max_bytes; }
  bool exists() const;
  /// Distinct runs held.
  long size() const;
  std::uint64_t file_bytes() const;
  /// Damaged regions skipped: each a stretch between two valid records (or before the
  /// first) where the framing or the checksum failed, one or several records' worth;
  /// never used.
  long corrupt_records() const;
  /// Records whose checksum holds but whose layout this build does not read (another
  /// flextune version's): never used, kept by compactions.
  long foreign_records() const;
  /// Records of a run held by an earlier record too (two writers that ran one key at once,
  /// or files joined by hand): the first is used.
  long duplicate_records() const;
  /// Whether loading stopped before the end because the scan's hashing budget was spent
  /// (then torn_tail_bytes() were not read, not necessarily a torn write).
  bool scan_stopped() const;
  /// Bytes at the end that are not (yet) a whole record: a torn last write.
  std::uint64_t torn_tail_bytes() const;
  /// Records dropped by the cap's compactions of this object.
  long dropped_by_cap() const;

  /// Every run held, oldest first (decoded; for list and export).
  std::vector<std::pair<RunKey, sim::SimulationResult>> records() const;

 private:
  struct Entry {
    std::string result;  ///< result_bytes()
    long sequence = 0;   ///< position in the file, for records()
  };
  void open_file();
  void load_from(std::uint64_t offset);  // under write_mutex_
  bool replaced_on_disk() const;
  // Under the file lock: the file's valid records and `incoming`, the newest distinct
  // runs filling `target_bytes`. False, with nothing written, when the scan of the file
  // stopped before its end (its budget spent).
  bool compact_and_write(const std::string& incoming, std::uint64_t target_bytes);
  void reload();

  class WriteLock;
  ArchiveOptions options_;
  int fd_ = -1;
  int lock_fd_ = -1;                 ///< "<path>.lock", opened at the first write
  bool empty_file_ = false;          ///< read-only, on an existing empty file: no records
  std::uint64_t loaded_offset_ = 0;  ///< bytes parsed into the index
  std::uint64_t file_bytes_ = 0;
  long corrupt_ = 0, foreign_ = 0, duplicates_ = 0, dropped_ = 0, next_sequence_ = 0;
  std::uint64_t torn_ = 0;
  bool scan_stopped_ = false;
  mutable std::shared_mutex index_mutex_;
  std::mutex write_mutex_;
  std::unordered_map<std::string, Entry> index_;
};

}  // namespace flextune::archive
