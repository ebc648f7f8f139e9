// The batch oracle's arithmetic for the avx512 instruction set (sim/batch_kernel.hpp).
// The standard headers first: they stay at the build's target.
#include <array>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>

// AVX-512 with DQ (and VL, BW, which every processor with DQ has): F alone has no move
// from a comparison's mask register to a vector of 64-bit lanes.
#pragma GCC target("avx512f,avx512dq,avx512vl,avx512bw")

#include <flextune/sim/batch_kernel.hpp>

namespace flextune::sim::fast::detail {

FLEXTUNE_BATCH_KERNEL_DEFINE(avx512)

}  // namespace flextune::sim::fast::detail
