#include "cli_mpi.hpp"

namespace flextune::cli {

namespace {
MpiPlace place;
std::function<std::vector<std::size_t>()> runs_per_rank;
}  // namespace

const MpiPlace& mpi_place() {
  return place;
}
void set_mpi_place(const MpiPlace& p) {
  place = p;
}

MpiUse mpi_use(const std::string& command) {
  if (command == "dataset") return MpiUse::dataset;
  if (command == "--version" || command == "--help" || command == "-h") return MpiUse::rank0_only;
  for (const char* c : {"sweep", "tune", "schedule"}) {
    if (command == c) return MpiUse::oracle_runs;
  }
  return MpiUse::refused;
}

std::string mpi_commands() {
  return "'dataset', 'sweep', 'tune' and 'schedule'";
}

void set_runs_per_rank(std::function<std::vector<std::size_t>()> counts) {
  runs_per_rank = std::move(counts);
}

nlohmann::json mpi_report() {
  if (!runs_per_rank) return nullptr;
  const std::vector<std::size_t> counts = runs_per_rank();
  return {{"ranks", counts.size()}, {"runs_per_rank", counts}};
}

}  // namespace flextune::cli
