// Clamped-free Euler-Bernoulli eigenfunctions of the bare beam (DESIGN §1), on ξ = x/L.
//   φ_i(ξ) = cosh β_iξ − cos β_iξ − σ_i (sinh β_iξ − sin β_iξ)
// normalised so that ∫₀¹ φ_i² dξ = 1 and |φ_i(1)| = 2.
#pragma once

namespace flextune::plant {

/// Largest number of retained modes (DESIGN §1 lists five β_i).
inline constexpr int kMaxModes = 5;

/// β_i of the clamped-free beam, i = 1..5 (DESIGN §1 values).
double beta(int mode);
/// σ_i = (cosh β_i + cos β_i) / (sinh β_i + sin β_i).
double sigma(int mode);

/// φ_i(ξ) and its first three derivatives with respect to ξ (order 0..3).
double phi(int mode, double xi, int derivative = 0);

/// ∫₀¹ ξ φ_i dξ = φ_i''(0)/β_i⁴ = 2/β_i² (by parts with φ'''' = β⁴φ and the free-end
/// conditions φ''(1) = φ'''(1) = 0); the tests check it against quadrature.
double first_moment(int mode);

}  // namespace flextune::plant
