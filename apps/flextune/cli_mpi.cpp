#include "cli_mpi.hpp"

namespace flextune::cli {

namespace {
MpiPlace place;
}  // namespace

const MpiPlace& mpi_place() {
  return place;
}
void set_mpi_place(const MpiPlace& p) {
  place = p;
}

bool farms_over_mpi(const std::string& command) {
  return command == "dataset";
}

}  // namespace flextune::cli
