// flextune archive list|export|compact|clear: the evaluation archive (docs/archive.md).
#include "cli_archive.hpp"
#include "cli_common.hpp"
#include "commands.hpp"

#include <flextune/archive/report.hpp>
#include <flextune/io/atomic_file.hpp>

#include <cstdio>
#include <memory>
#include <stdexcept>

namespace flextune::cli {

namespace {

struct ArchiveCommandOptions {
  std::string action, path, out;
  bool json = false;
};

constexpr const char* kActions = "list, export, compact, clear";

// The archive this command works on: --archive, else $FLEXTUNE_ARCHIVE, else the default
// (never none: there is no archive to list when it is off).
std::filesystem::path archive_path(const ArchiveCommandOptions& o) {
  const auto p = archive::choose_archive_path(
      o.path.empty() ? std::nullopt : std::optional<std::filesystem::path>(o.path), false);
  if (!p) {
    throw std::invalid_argument(
        "--archive: FLEXTUNE_ARCHIVE is 'off' (no archive); give --archive PATH to name one");
  }
  return *p;
}

// `source`: archive_source(), to name where the path came from.
std::unique_ptr<archive::Archive> open(const std::filesystem::path& path, bool read_only,
                                       const std::string& source) {
  archive::ArchiveOptions options;
  options.path = path;
  options.read_only = read_only;
  options.on_lock_wait = print_lock_wait;
  try {
    return std::make_unique<archive::Archive>(options);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(source + ": " + e.what());
  } catch (const std::exception& e) {
    throw std::runtime_error(source + ": " + e.what());
  }
}

void run_archive(const ArchiveCommandOptions& o) {
  if (o.action != "list" && o.action != "export" && o.action != "compact" && o.action != "clear") {
    throw std::invalid_argument("archive: unknown action '" + o.action + "' (actions: " + kActions +
                                ")");
  }
  if (!o.out.empty() && o.action != "export") {
    throw std::invalid_argument("--out applies to 'archive export' only");
  }
  if (o.json && o.action != "list") {
    throw std::invalid_argument("--json applies to 'archive list' only");
  }
  const std::filesystem::path path = archive_path(o);
  const std::string source = archive_source(o.path);
  if (o.action == "list") {
    const auto a = open(path, true, source);
    report_archive_damage(*a);
    const archive::ArchiveSummary s = archive::summarize(*a);
    if (o.json) {
      print_json(s.to_json());
    } else {
      std::printf("%s", s.text().c_str());
    }
    return;
  }
  if (o.action == "export") {
    if (o.out.empty()) throw std::invalid_argument("archive export: --out file.csv is required");
    // The archive is the input: never written over by its own export, nor its lock file
    // (replaced, it would let two writers lock different files).
    io::check_outputs(
        {{"--out", o.out}},
        {{source, path.string()}, {source + "'s lock file", archive::lock_path(path).string()}});
    const auto a = open(path, true, source);
    if (!a->exists()) {
      throw std::invalid_argument(source + ": no archive at " + path.string() +
                                  " (nothing to export)");
    }
    report_archive_damage(*a);
    io::write_file_atomically(o.out, archive::export_csv(*a));
    std::printf("wrote %s: %ld records from %s\n", o.out.c_str(), a->size(), path.c_str());
    return;
  }
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    std::printf("archive %s: nothing to %s (no such file)\n", path.c_str(), o.action.c_str());
    return;
  }
  const auto a = open(path, false, source);  // refuses a file that is not an archive: left alone
  if (o.action == "compact") {
    const archive::CompactReport r = a->compact();
    std::printf("compacted %s: %ld runs kept", path.c_str(), r.runs_kept);
    if (r.foreign_kept > 0) {
      std::printf(" and %ld record(s) of another flextune version", r.foreign_kept);
    }
    std::printf(
        "; dropped %ld duplicate record(s), %ld damaged region(s), %llu torn bytes; "
        "%llu -> %llu bytes\n",
        r.duplicates_dropped, r.damaged_regions_dropped,
        static_cast<unsigned long long>(r.torn_bytes_dropped),
        static_cast<unsigned long long>(r.bytes_before),
        static_cast<unsigned long long>(r.bytes_after));
    return;
  }
  // clear
  const long n = a->size();
  a->clear();
  std::printf("cleared %s: %ld records removed\n", path.c_str(), n);
}

}  // namespace

void add_archive_command(CLI::App& app) {
  auto o = std::make_shared<ArchiveCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "archive",
      "the evaluation archive of oracle runs: list (summary), export --out file.csv, compact "
      "(rewrite without damage and duplicates), clear");
  cmd->add_option("action", o->action, std::string("what to do: ") + kActions)->required();
  cmd->add_option("--archive", o->path,
                  "the archive file (default: $FLEXTUNE_ARCHIVE, else "
                  "$XDG_CACHE_HOME/flextune/archive/oracle-runs.ftarc)");
  cmd->add_option("--out", o->out, "export: the CSV file to write (one row per record)");
  cmd->add_flag("--json", o->json, "list: print one JSON object");
  cmd->callback([o] { run_archive(*o); });
}

}  // namespace flextune::cli
