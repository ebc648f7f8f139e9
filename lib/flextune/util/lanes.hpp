// Element-wise arithmetic written once for a double and for a pack of doubles (one
// independent system per lane), so that a kernel templated on the element type performs,
// lane by lane, exactly the operations of the scalar code: the batch oracle
// (sim/batch_oracle.hpp) gives bit for bit the results of single runs. That holds because
// every operation used here is IEEE-exact element-wise (+ − × ÷, √, comparisons, sign and
// bit manipulation) and because the files that use it are compiled with
// -ffp-contract=off (lib/CMakeLists.txt): GCC contracts a·b + c into an FMA in C++ whenever
// the target has one (AVX-512 implies FMA), which rounds once instead of twice.
//
// The pack is GCC's vector extension (also Clang's): 8 doubles, one AVX-512 register; the
// portable build (SSE2) splits it into four 2-wide operations. Measured (bench_simulation,
// BM_Batch*): see docs/performance.md.
//
// log and exp: the step-size controller needs x^p; the C library's pow costs ~45 ns a call
// (two a step, per system: more than the batch's whole budget per step) and has no
// element-wise equivalent with the same rounding. fast_log/fast_exp are polynomials in
// IEEE arithmetic (relative error < 1e-13, test_lanes), the same
// bits for a double and for each lane.
#pragma once

#include <bit>
#include <cstdint>

// Every function here is inlined into its caller, so the ABI of passing a pack by value
// (which GCC notes differs with and without AVX-512) never applies.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"

namespace flextune::lanes {

inline constexpr int kLanes = 8;

using Doubles = double __attribute__((vector_size(8 * kLanes)));
/// A lane mask: −1 (all bits) where true, 0 where false, as vector comparisons give.
using Mask = decltype(Doubles{} < Doubles{});

// --- one double ---------------------------------------------------------------------------
[[gnu::always_inline]] inline double abs(double x) {
  return __builtin_fabs(x);
}
[[gnu::always_inline]] inline bool any(bool m) {
  return m;
}
[[gnu::always_inline]] inline double select(bool m, double a, double b) {
  return m ? a : b;
}
[[gnu::always_inline]] inline std::int64_t bits(double x) {
  return std::bit_cast<std::int64_t>(x);
}
[[gnu::always_inline]] inline double from_bits(std::int64_t b) {
  return std::bit_cast<double>(b);
}

// --- a pack -------------------------------------------------------------------------------
[[gnu::always_inline]] inline Doubles broadcast(double x) {
  return Doubles{} + x;
}
[[gnu::always_inline]] inline Mask bits(Doubles x) {
  return std::bit_cast<Mask>(x);
}
[[gnu::always_inline]] inline Doubles from_bits(Mask b) {
  return std::bit_cast<Doubles>(b);
}
/// a where m, else b. As a bit blend: GCC 12 compiles the vector `m ? a : b` lane by lane.
[[gnu::always_inline]] inline Doubles select(Mask m, Doubles a, Doubles b) {
  return std::bit_cast<Doubles>((std::bit_cast<Mask>(a) & m) | (std::bit_cast<Mask>(b) & ~m));
}
[[gnu::always_inline]] inline Mask select(Mask m, Mask a, Mask b) {
  return (a & m) | (b & ~m);
}
[[gnu::always_inline]] inline Doubles abs(Doubles x) {
  return from_bits(bits(x) & (Mask{} + 0x7fffffffffffffffL));
}
[[gnu::always_inline]] inline bool any(Mask m) {
  auto r = m[0] * 0;
  for (int l = 0; l < kLanes; ++l) r |= m[l];
  return r != 0;
}

// --- both ---------------------------------------------------------------------------------
/// std::fmax's value for these arguments (the other one when one is NaN).
[[gnu::always_inline]] inline double max_of(double a, double b) {
  return (a > b) || (b != b) ? a : b;
}
[[gnu::always_inline]] inline Doubles max_of(Doubles a, Doubles b) {
  return select((a > b) | (b != b), a, b);
}

/// √x, correctly rounded (IEEE), for x ≥ 0.
[[gnu::always_inline]] inline double sqrt(double x) {
  return __builtin_sqrt(x);
}
[[gnu::always_inline]] inline Doubles sqrt(Doubles x) {
  Doubles r;
  for (int l = 0; l < kLanes; ++l) r[l] = __builtin_sqrt(x[l]);
  return r;
}

/// ln x for finite x > 0 (a subnormal x gives a finite value ≤ ln 2^-1022, not ln x; the
/// controller clamps those cases anyway). x = 2^e·m, m in [√½, √2); ln m = 2 artanh(t),
/// t = (m − 1)/(m + 1), |t| ≤ 0.1716, by its series to t^15 (next term < 3e-14 of ln 2).
template <class T>
[[gnu::always_inline]] inline T fast_log(T x) {
  // Integer ↔ double conversions are avoided (AVX-512F has none for 64-bit integers; GCC
  // would do them lane by lane): the exponent field e is read as the double 2^52 + e.
  const auto b = bits(x);
  const T field = from_bits((b >> 52) | 0x4330000000000000L) - 4503599627370496.0;
  T m = from_bits((b & 0x000fffffffffffffL) | 0x3ff0000000000000L);
  const auto big = m > 1.41421356237309504880;
  m = select(big, m * 0.5, m);
  const T ed = (field - 1023.0) + select(big, T{} + 1.0, T{});
  const T t = (m - 1.0) / (m + 1.0);
  const T t2 = t * t;
  const T series =
      1.0 +
      t2 * (1.0 / 3 +
            t2 * (1.0 / 5 +
                  t2 * (1.0 / 7 +
                        t2 * (1.0 / 9 + t2 * (1.0 / 11 + t2 * (1.0 / 13 + t2 * (1.0 / 15)))))));
  return ed * 0.693147180559945286226764 + (ed * 2.319046813846299558417771e-17 + 2.0 * t * series);
}

/// e^y for |y| ≤ 700: y = n ln 2 + r, |r| ≤ ½ ln 2 (ln 2 in two parts, so r is exact to
/// ~1e-19), e^r by its Taylor series to r^13 (next term < 2e-17).
template <class T>
[[gnu::always_inline]] inline T fast_exp(T y) {
  constexpr double kRound = 6755399441055744.0;  // 1.5·2^52: x + kRound − kRound rounds x
  const T shifted = y * 1.44269504088896338700 + kRound;
  const T n = shifted - kRound;
  // n as an integer without a conversion: the low bits of `shifted`.
  const auto n_int = bits(shifted) - std::bit_cast<std::int64_t>(kRound);
  const T r = (y - n * 0.693147180559945286226764) - n * 2.319046813846299558417771e-17;
  T p = T{} + 1.0 / 6227020800.0;  // 1/13!
  p = p * r + 1.0 / 479001600.0;
  p = p * r + 1.0 / 39916800.0;
  p = p * r + 1.0 / 3628800.0;
  p = p * r + 1.0 / 362880.0;
  p = p * r + 1.0 / 40320.0;
  p = p * r + 1.0 / 5040.0;
  p = p * r + 1.0 / 720.0;
  p = p * r + 1.0 / 120.0;
  p = p * r + 1.0 / 24.0;
  p = p * r + 1.0 / 6.0;
  p = p * r + 0.5;
  p = p * r + 1.0;
  p = p * r + 1.0;
  return p * from_bits((n_int + 1023) << 52);
}

}  // namespace flextune::lanes

#pragma GCC diagnostic pop
