// Under mpirun -np 3: a data set's workers evaluate with their own options (each rank
// parses the command line and reads the plant file on its node), so the MPI
// farm checks every worker's evaluation provenance against rank 0's
// (data::evaluation_provenance). Here rank 2 has another law and rank 1 rank 0's: the run
// on rank 0 must stop with rank 2 and the differing key named, not write rows of two
// recipes; a second run with matching options on every rank must succeed.
#include <flextune/data/generate.hpp>
#include <flextune/farm/mpi_farm.hpp>

#include <mpi.h>

#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>

#include "check.hpp"

using namespace flextune;

namespace {

data::GenerateOptions options(const std::string& law) {
  data::GenerateOptions o;
  o.n = 24;
  o.seed = 3;
  o.law = law;
  o.threads = 1;
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  farm::MpiSession mpi(&argc, &argv);
  CHECK(mpi.size() == 3);
  // Run 1: rank 2 evaluates with "pd". Run 2: every rank with "mpid".
  for (int run = 1; run <= 2; ++run) {
    const std::string law = run == 1 && mpi.rank() == 2 ? "pd" : "mpid";
    data::GenerateOptions o = options(law);
    if (mpi.rank() != 0) {
      (void)farm::serve_worker(o, "");
      continue;
    }
    auto f = std::make_shared<farm::MpiFarm>();
    o.farm = f;
    o.threads_evaluate = false;  // every row on a worker: each gets chunks
    std::string error;
    data::Dataset d;
    try {
      d = data::generate(o);
    } catch (const std::runtime_error& e) {
      error = e.what();
    }
    f->finish();
    if (run == 1) {
      std::printf("run 1 (rank 2 with law pd): %s\n", error.c_str());
      CHECK(error.find("rank 2: its options differ from rank 0's: 'law' is \"pd\" on this "
                       "rank but \"mpid\" on rank 0") != std::string::npos);
    } else {
      std::printf("run 2 (every rank with mpid): '%s', %zu rows\n", error.c_str(),
                  d.criterion.size());
      CHECK(error.empty());
      CHECK(d.criterion.size() == 24);
    }
  }
  MPI_Barrier(MPI_COMM_WORLD);
  return mpi.rank() == 0 ? flextune_test::report() : 0;
}
