// Output options (--out, --csv, --plot) of every command: an empty file name is refused
// while parsing, so that an output asked for is never skipped in silence.
#pragma once

#include <CLI/CLI.hpp>

namespace flextune::cli {

/// Adds to each subcommand's --out, --csv and --plot a check refusing an empty value
/// ("--out: empty file name ..."; a parse error, exit 2). Call after adding the commands.
void refuse_empty_output_names(CLI::App& app);

}  // namespace flextune::cli
