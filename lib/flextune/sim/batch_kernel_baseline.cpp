// The batch oracle's arithmetic for the build's own instruction set (sim/batch_kernel.hpp).
// The standard headers first: they stay at the build's target.
#include <array>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include <flextune/sim/batch_kernel.hpp>

namespace flextune::sim::fast::detail {

FLEXTUNE_BATCH_KERNEL_DEFINE(baseline)

}  // namespace flextune::sim::fast::detail
