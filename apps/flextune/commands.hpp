// Each command of the flextune CLI registers itself on the app; one file per command.
// Commands are thin: they parse options, call the library, and print or write results.
#pragma once

#include "cli_archive.hpp"

#include <CLI/CLI.hpp>

#include <string>

namespace flextune::cli {

void add_simulate_command(CLI::App& app);
void add_tune_command(CLI::App& app);
void add_sweep_command(CLI::App& app);
void add_compare_command(CLI::App& app);
// (more commands are added here by their own files)
void add_dataset_command(CLI::App& app);
void add_train_command(CLI::App& app);
void add_predict_command(CLI::App& app);
void add_adaptive_command(CLI::App& app);
void add_check_command(CLI::App& app);
void add_study_command(CLI::App& app);
void add_merge_command(CLI::App& app);
void add_schedule_command(CLI::App& app);
void add_archive_command(CLI::App& app);

/// `tune --study`: the options that go with a study file (the rest is the file's).
struct TuneStudyOptions {
  std::string study_path, model_path, plot_path;
  bool json = false;
  bool allow_model_mismatch = false;
  ArchiveCliOptions archive;  ///< --archive, --no-archive
};
/// Tunes the study (cmd_study.cpp): prints TuneSummary::full_report() or, with json,
/// to_json(); plots after printing. Returns 0 when feasible, 3 when not (the violated
/// requirements named on stderr); bad input throws std::invalid_argument.
int run_tune_study(const TuneStudyOptions& options);

}  // namespace flextune::cli
