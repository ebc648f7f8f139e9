// The batch oracle's arithmetic for the avx2 instruction set (sim/batch_kernel.hpp).
// The standard headers first: they stay at the build's target.
#include <array>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>

#pragma GCC target("avx2")

#include <flextune/sim/batch_kernel.hpp>

namespace flextune::sim::fast::detail {

FLEXTUNE_BATCH_KERNEL_DEFINE(avx2)

}  // namespace flextune::sim::fast::detail
