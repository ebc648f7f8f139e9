#include <flextune/util/joined.hpp>
// flextune command line: tunes controller gains by optimisation (see README.md).
#include "cli_common.hpp"
#include "cli_mpi.hpp"
#include "cli_outputs.hpp"
#include "commands.hpp"

#ifdef FLEXTUNE_WITH_MPI
#include <flextune/farm/mpi_farm.hpp>
#include <flextune/farm/mpi_run_farm.hpp>
#endif

#include <algorithm>
#include <cstdio>
#include <exception>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

using flextune::util::joined;

std::string suggestion(const std::string& word, const std::vector<std::string>& candidates) {
  const std::string near = flextune::cli::nearest(word, candidates);
  return near.empty() ? std::string() : "; did you mean '" + near + "'?";
}

CLI::App* find_command(CLI::App& app, const std::string& name) {
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) {
    if (sub->get_name() == name) return sub;
  }
  return nullptr;
}

// What CLI11 would answer unhelpfully ("A subcommand is required", "The following
// arguments were not expected"): no command, `help`, an unknown command, an unknown
// option of a command. Returns the exit code when the command line is handled here.
std::optional<int> check_command_line(CLI::App& app, int argc, char** argv) {
  const std::vector<std::string> commands = flextune::cli::command_names(app);
  if (argc < 2) {
    std::fprintf(stderr, "flextune: a command is required: %s (flextune help lists them)\n",
                 joined(commands).c_str());
    return 2;
  }
  const std::string first = argv[1];
  if (first == "help") {
    if (argc == 2) {
      std::printf("%s", app.help().c_str());
      return 0;
    }
    const std::string name = argv[2];
    if (CLI::App* sub = find_command(app, name); sub != nullptr && argc == 3) {
      std::printf("%s", sub->help().c_str());
      return 0;
    }
    std::fprintf(stderr, "flextune help: unknown command '%s'%s (commands: %s)\n", name.c_str(),
                 suggestion(name, commands).c_str(), joined(commands).c_str());
    return 2;
  }
  if (first.empty() || first[0] == '-') {
    if (first == "--help" || first == "-h" || first == "--version") return std::nullopt;
    std::fprintf(stderr, "flextune: unknown option '%s'%s (a command comes first: %s)\n",
                 first.c_str(), suggestion(first, {"--help", "--version"}).c_str(),
                 joined(commands).c_str());
    return 2;
  }
  CLI::App* sub = find_command(app, first);
  if (sub == nullptr) {
    std::fprintf(stderr, "flextune: unknown command '%s'%s (commands: %s)\n", first.c_str(),
                 suggestion(first, commands).c_str(), joined(commands).c_str());
    return 2;
  }
  std::vector<std::string> options;
  for (const CLI::Option* o : sub->get_options()) {
    for (const std::string& name : o->get_lnames()) options.push_back("--" + name);
  }
  for (int i = 2; i < argc; ++i) {
    const std::string token = argv[i];
    if (token.size() <= 2 || token.compare(0, 2, "--") != 0) continue;
    const std::string name = token.substr(0, token.find('='));
    if (std::find(options.begin(), options.end(), name) != options.end()) continue;
    std::fprintf(stderr, "flextune %s: unknown option '%s'%s (flextune %s --help lists them)\n",
                 first.c_str(), name.c_str(), suggestion(name, options).c_str(), first.c_str());
    return 2;
  }
  return std::nullopt;
}

#ifdef FLEXTUNE_WITH_MPI
// Rank 0's farm of oracle runs, installed for the command (every OracleObjective run goes
// to it), its counts reported in the command's JSON.
class RunFarmInstalled {
 public:
  RunFarmInstalled() : install_(&farm_) {
    flextune::cli::set_runs_per_rank([this] { return farm_.runs_per_rank(); });
  }
  ~RunFarmInstalled() { flextune::cli::set_runs_per_rank({}); }

 private:
  flextune::farm::MpiRunFarm farm_;
  flextune::tune::ScopedRunFarm install_;
};

// Every rank must run rank 0's flextune and command line: a data set's workers compute
// rows with their own options, the run farm's with their own oracle, and ranks of two
// commands would wait on each other for ever. Collective; 2 (rank 0 says which ranks
// differ) or 0.
int refuse_ranks_that_differ(const flextune::farm::MpiSession& mpi, int argc, char** argv) {
  std::string command_line;
  for (int i = 1; i < argc; ++i) command_line.append(argv[i]).push_back('\0');
  const struct {
    std::string value;
    const char* what;
  } checks[] = {
      {FLEXTUNE_VERSION, "another flextune version"},
      {command_line, "another command line (an MPMD launch 'mpirun ... : ...' is not supported)"}};
  for (const auto& check : checks) {
    const std::vector<int> differing = mpi.ranks_differing_from_rank0(check.value);
    if (differing.empty()) continue;
    if (mpi.rank() == 0) {
      std::vector<std::string> ranks;
      for (int r : differing) ranks.push_back(std::to_string(r));
      std::fprintf(stderr,
                   "flextune: error: under mpirun every rank runs rank 0's flextune and command "
                   "line; rank%s %s run%s %s\n",
                   differing.size() > 1 ? "s" : "", flextune::util::joined(ranks).c_str(),
                   differing.size() > 1 ? "" : "s", check.what);
    }
    return 2;
  }
  return 0;
}
#endif

}  // namespace

int main(int argc, char** argv) {
#ifdef FLEXTUNE_WITH_MPI
  // Only under a launcher: a plain run never starts MPI (which costs time and, as a
  // singleton, may start a daemon).
  std::optional<flextune::farm::MpiSession> mpi;
  // After mpi: destroyed first, so that the workers are released before MPI_Finalize.
  std::optional<RunFarmInstalled> run_farm;
  if (flextune::farm::launched_by_mpi()) {
    try {
      mpi.emplace(&argc, &argv);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "flextune: error: %s\n", e.what());
      return 1;
    }
    flextune::cli::set_mpi_place({mpi->rank(), mpi->size()});
    if (mpi->size() > 1) {
      if (const int code = refuse_ranks_that_differ(*mpi, argc, argv)) return code;
    }
    const flextune::cli::MpiUse use =
        argc < 2 ? flextune::cli::MpiUse::refused : flextune::cli::mpi_use(argv[1]);
    if (mpi->size() > 1 && use == flextune::cli::MpiUse::rank0_only) {
      if (mpi->rank() != 0) return 0;  // --version, --help: printed once, by rank 0
    } else if (mpi->size() > 1 && use == flextune::cli::MpiUse::refused) {
      if (mpi->rank() == 0) {
        std::fprintf(stderr,
                     "flextune: error: under mpirun with %d ranks only %s run (on all ranks "
                     "together); run '%s' without mpirun\n",
                     mpi->size(), flextune::cli::mpi_commands().c_str(),
                     argc < 2 ? "flextune" : argv[1]);
      }
      return 2;
    }
    if (mpi->size() > 1 && use == flextune::cli::MpiUse::oracle_runs) {
      if (mpi->rank() != 0) {
        // A worker needs nothing of the command line: each chunk carries whole run keys.
        try {
          (void)flextune::farm::serve_run_worker();
          return 0;
        } catch (const std::exception& e) {
          std::fprintf(stderr, "flextune: error: rank %d: %s\n", mpi->rank(), e.what());
          return 1;
        }
      }
      run_farm.emplace();
    }
  }
#endif
  CLI::App app{"flextune: tune controller gains of a flexible arm by optimisation", "flextune"};
  app.require_subcommand(1);
  app.fallthrough(false);
  // CLI11's own refusals ("--archive excludes --no-archive", "action is required") in the
  // form of every other error: the command, "error:", where to look. Set before the
  // commands are added, which copy it.
  app.failure_message([](const CLI::App* parsed, const CLI::Error& e) {
    std::string where = "flextune";
    for (const CLI::App* command : parsed->get_subcommands()) where += " " + command->get_name();
    return where + ": error: " + e.what() + " (" + where + " --help lists the options)\n";
  });
  app.set_version_flag("--version", std::string("flextune ") + FLEXTUNE_VERSION,
                       "print flextune's version and exit");
  flextune::cli::add_simulate_command(app);
  flextune::cli::add_tune_command(app);
  flextune::cli::add_sweep_command(app);
  flextune::cli::add_compare_command(app);
  flextune::cli::add_dataset_command(app);
  flextune::cli::add_train_command(app);
  flextune::cli::add_predict_command(app);
  flextune::cli::add_adaptive_command(app);
  flextune::cli::add_check_command(app);
  flextune::cli::add_study_command(app);
  flextune::cli::add_merge_command(app);
  flextune::cli::add_schedule_command(app);
  flextune::cli::add_archive_command(app);
  flextune::cli::refuse_empty_output_names(app);
  flextune::cli::refuse_empty_values(app);
  if (const std::optional<int> code = check_command_line(app, argc, argv)) return *code;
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
