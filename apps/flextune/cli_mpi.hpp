// The CLI under an MPI launcher (mpirun -np P flextune dataset ...): main() starts MPI
// when the launcher's environment is there, and the commands that farm their oracle runs
// ask here which rank they are. Without FLEXTUNE_WITH_MPI every process is rank 0 of 1.
#pragma once

#include <nlohmann/json.hpp>

#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace flextune::cli {

struct MpiPlace {
  int rank = 0;
  int size = 1;  ///< 1: no MPI job (or a job of one rank): the threaded run
};

/// Where this process stands; set once by main().
const MpiPlace& mpi_place();
void set_mpi_place(const MpiPlace& place);

/// How a command runs under mpirun with more than one rank.
enum class MpiUse {
  /// Refused: each rank would run it whole, and write the same files.
  refused,
  /// `dataset`: every rank parses the command; rank 0 farms the design's chunks
  /// (farm/mpi_farm.hpp).
  dataset,
  /// sweep, tune (with or without a study), schedule: rank 0 runs the command with its oracle runs
  /// farmed
  /// (farm/mpi_run_farm.hpp); the other ranks only evaluate.
  oracle_runs,
  /// --version, --help: rank 0 prints, the others end at once.
  rank0_only,
};
MpiUse mpi_use(const std::string& command);
/// The commands that run under mpirun, for the refusal's message.
std::string mpi_commands();

/// What the command's JSON reports under mpirun (DESIGN §12): the runs each rank
/// evaluated, rank 0 first; set by main() while a farm of oracle runs is installed.
void set_runs_per_rank(std::function<std::vector<std::size_t>()> counts);
/// {"ranks": P, "runs_per_rank": [...]} while a farm is installed, else null.
nlohmann::json mpi_report();

}  // namespace flextune::cli
