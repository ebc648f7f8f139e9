// flextune command line: tunes controller gains by optimisation (see README.md).
#include "cli_outputs.hpp"
#include "commands.hpp"

#include <cstdio>
#include <exception>
#include <stdexcept>

int main(int argc, char** argv) {
  CLI::App app{"flextune: tune controller gains of a flexible arm by optimisation"};
  app.require_subcommand(1);
  app.fallthrough(false);
  flextune::cli::add_simulate_command(app);
  flextune::cli::add_tune_command(app);
  flextune::cli::add_sweep_command(app);
  flextune::cli::add_compare_command(app);
  flextune::cli::add_dataset_command(app);
  flextune::cli::add_train_command(app);
  flextune::cli::add_predict_command(app);
  flextune::cli::add_adaptive_command(app);
  flextune::cli::add_check_command(app);
  flextune::cli::refuse_empty_output_names(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::RuntimeError& e) {
    return e.get_exit_code();  // a command's own result, e.g. 3: unstable
  } catch (const CLI::ParseError& e) {
    // --help and --version exit 0; every other parse error is bad input, exit code 2
    // as documented (CLI11's own codes, 105, 109, ..., are not).
    return app.exit(e) == 0 ? 0 : 2;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "flextune: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "flextune: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
