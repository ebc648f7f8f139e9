// The CLI under an MPI launcher (mpirun -np P flextune dataset ...): main() starts MPI
// when the launcher's environment is there, and the commands that farm their oracle runs
// ask here which rank they are. Without FLEXTUNE_WITH_MPI every process is rank 0 of 1.
#pragma once

#include <optional>
#include <string>

namespace flextune::cli {

struct MpiPlace {
  int rank = 0;
  int size = 1;  ///< 1: no MPI job (or a job of one rank): the threaded run
};

/// Where this process stands; set once by main().
const MpiPlace& mpi_place();
void set_mpi_place(const MpiPlace& place);

/// Commands that farm their oracle runs over MPI ranks; under mpirun with more than one
/// rank the others are refused (each rank would run them whole, and write the same files).
bool farms_over_mpi(const std::string& command);

}  // namespace flextune::cli
