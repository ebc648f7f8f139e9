// Each command of the flextune CLI registers itself on the app; one file per command.
// Commands are thin: they parse options, call the library, and print or write results.
#pragma once

#include <CLI/CLI.hpp>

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

}  // namespace flextune::cli
