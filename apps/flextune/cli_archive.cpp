#include "cli_archive.hpp"

#include <cstdio>
#include <cstdlib>
#include <stdexcept>

namespace flextune::cli {

void add_archive_options(CLI::App& cmd, ArchiveCliOptions& o) {
  CLI::Option* path = cmd.add_option(
      "--archive", o.path,
      "evaluation archive file (default: $FLEXTUNE_ARCHIVE, else "
      "$XDG_CACHE_HOME/flextune/archive/oracle-runs.ftarc): oracle runs held there are not "
      "run again, new ones are added");
  CLI::Option* off =
      cmd.add_flag("--no-archive", o.disabled, "run every oracle evaluation; store none");
  path->excludes(off);
}

void report_archive_damage(const archive::Archive& a) {
  if (a.corrupt_records() > 0) {
    std::fprintf(stderr,
                 "flextune: archive %s: %ld damaged region(s) skipped (framing or checksum "
                 "wrong; never used)\n",
                 a.path().c_str(), a.corrupt_records());
  }
  if (a.foreign_records() > 0) {
    std::fprintf(stderr,
                 "flextune: archive %s: %ld record(s) of another flextune version (their checksum "
                 "holds, their layout is not this build's); kept, not used\n",
                 a.path().c_str(), a.foreign_records());
  }
  if (a.scan_stopped()) {
    std::fprintf(stderr,
                 "flextune: archive %s: the last %llu bytes were not read (a region of record "
                 "headers claiming more bytes than a scan may hash: damaged or hostile); any "
                 "runs there are not used\n",
                 a.path().c_str(), static_cast<unsigned long long>(a.torn_tail_bytes()));
  } else if (a.torn_tail_bytes() > 0) {
    std::fprintf(stderr,
                 "flextune: archive %s: %llu bytes at the end are not a whole record (a write "
                 "cut short); ignored\n",
                 a.path().c_str(), static_cast<unsigned long long>(a.torn_tail_bytes()));
  }
}

void print_lock_wait(const std::string& message) {
  std::fprintf(stderr, "flextune: %s\n", message.c_str());
}

std::string archive_source(const std::string& option_path) {
  if (!option_path.empty()) return "--archive";
  const char* env = std::getenv("FLEXTUNE_ARCHIVE");
  return env != nullptr && *env != '\0' ? "FLEXTUNE_ARCHIVE" : "the default archive";
}

io::PathOption archive_input(const ArchiveCliOptions& o) {
  const auto path = archive::choose_archive_path(
      o.path.empty() ? std::nullopt : std::optional<std::filesystem::path>(o.path), o.disabled);
  return {archive_source(o.path), path ? *path : std::filesystem::path()};
}

io::PathOption archive_lock_input(const ArchiveCliOptions& o) {
  const io::PathOption archive = archive_input(o);
  return {archive.option + "'s lock file",
          archive.path.empty() ? std::filesystem::path() : archive::lock_path(archive.path)};
}

std::unique_ptr<archive::Archive> open_archive(const ArchiveCliOptions& o) {
  const auto path = archive::choose_archive_path(
      o.path.empty() ? std::nullopt : std::optional<std::filesystem::path>(o.path), o.disabled);
  if (!path) return nullptr;
  archive::ArchiveOptions options;
  options.path = *path;
  options.on_lock_wait = print_lock_wait;
  std::unique_ptr<archive::Archive> a;
  try {
    a = std::make_unique<archive::Archive>(options);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(archive_source(o.path) + ": " + e.what());
  } catch (const std::exception& e) {
    throw std::runtime_error(archive_source(o.path) + ": " + e.what());
  }
  report_archive_damage(*a);
  return a;
}

}  // namespace flextune::cli
