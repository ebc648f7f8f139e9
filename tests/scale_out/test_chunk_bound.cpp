// The MPI farm's chunk bounds sized from the oracle's measured time per pattern
// (farm::chunk_bound, farm/mpi_farm.hpp): the fixed bounds until a time is known, then
// kMinChunk_s and kMaxChunk_s of work, so that a message's cost stays a small share of a
// chunk whatever the oracle costs (the batch oracle's ~70 µs, a 3 ms run). No MPI needed.
#include <flextune/farm/mpi_farm.hpp>

#include "check.hpp"

using namespace flextune::farm;

int main() {
  // Unknown time per pattern (no results yet): the fallback.
  CHECK(chunk_bound(kMinChunk_s, 0.0, kMinChunk) == kMinChunk);
  CHECK(chunk_bound(kMaxChunk_s, -1.0, kMaxChunk) == kMaxChunk);
  // The batch oracle: 5 ms / 70 µs = 71.4 -> 72 patterns, 0.1 s / 70 µs -> 1429.
  CHECK(chunk_bound(kMinChunk_s, 70e-6, kMinChunk) == 72);
  CHECK(chunk_bound(kMaxChunk_s, 70e-6, kMaxChunk) == 1429);
  // A 3 ms oracle: about the fixed bounds of before (4 and 32).
  CHECK(chunk_bound(kMinChunk_s, 3e-3, kMinChunk) == 2);
  CHECK(chunk_bound(kMaxChunk_s, 3e-3, kMaxChunk) == 34);
  // A slow oracle: one pattern at least; a near-free one: bounded.
  CHECK(chunk_bound(kMinChunk_s, 10.0, kMinChunk) == 1);
  CHECK(chunk_bound(kMaxChunk_s, 1e-15, kMaxChunk) == 10'000'000);
  return flextune_test::report();
}
