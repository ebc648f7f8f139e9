// Optimised kernels for SUNDIALS' serial N_Vector, installed into a vector's ops table.
//
// Why hand-written: Debian's SUNDIALS 6.4.1 packages are compiled without optimisation
// (every function spills its arguments to the stack; see docs/performance.md). With a
// 7-element state the integrators spend most of their time in these vector kernels, not
// in the model: N_VLinearCombination_Serial alone took 55 % of a simulation. SUNDIALS
// lets a user replace any vector operation through the ops table, and vectors cloned
// from the template (all of the integrator's internal vectors) inherit it. Semantics are
// those of the SUNDIALS serial implementation.
#pragma once

#include <sundials/sundials_nvector.h>

namespace flextune::sundials {

/// Replaces the hot operations of serial vector `v` by optimised ones. Call it on the
/// template vector before handing it to an integrator.
void install_fast_serial_ops(N_Vector v);

}  // namespace flextune::sundials
