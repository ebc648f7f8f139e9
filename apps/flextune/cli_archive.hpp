// --archive PATH and --no-archive, for the commands whose oracle runs go to the
// evaluation archive (docs/archive.md): tune (and tune --study), schedule, sweep.
#pragma once

#include <flextune/archive/archive.hpp>
#include <flextune/io/atomic_file.hpp>

#include <CLI/CLI.hpp>

#include <memory>
#include <string>

namespace flextune::cli {

struct ArchiveCliOptions {
  std::string path;       ///< --archive; empty: $FLEXTUNE_ARCHIVE, else the default
  bool disabled = false;  ///< --no-archive
};
void add_archive_options(CLI::App& cmd, ArchiveCliOptions& options);

/// The archive the options choose (archive::choose_archive_path), opened; nullptr for none.
/// A corrupt record skipped is reported on stderr (the rest is used). Throws as
/// archive::Archive does (std::invalid_argument, exit code 2, for a file that is not an
/// archive, naming the option; std::runtime_error, 1, for one that cannot be read).
std::unique_ptr<archive::Archive> open_archive(const ArchiveCliOptions& options);

/// The archive file the options choose, as an input of the command's check_outputs (an
/// output written over it would destroy every run it holds); an empty path for none.
io::PathOption archive_input(const ArchiveCliOptions& options);
/// Its lock file ("<archive>.lock"), an input too: no output may replace it.
io::PathOption archive_lock_input(const ArchiveCliOptions& options);

/// Where the archive's path came from, for messages: "--archive" when given, else
/// "FLEXTUNE_ARCHIVE" when that is set, else "the default archive".
std::string archive_source(const std::string& option_path);

/// stderr notes of what the archive skipped: corrupt records, a torn tail.
void report_archive_damage(const archive::Archive& archive);

/// ArchiveOptions::on_lock_wait for every command: the sentence on stderr.
void print_lock_wait(const std::string& message);

}  // namespace flextune::cli
