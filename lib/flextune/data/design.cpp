#include <flextune/data/design.hpp>

#include <algorithm>
#include <limits>
#include <numeric>
#include <stdexcept>

// Why a hand-written Sobol' generator: no Debian package installed with flextune's
// dependencies (Eigen, SUNDIALS, NLopt, Ceres, Boost is not among them) provides one,
// and 5 dimensions need only four primitive polynomials. The direction numbers are
// Joe & Kuo's "new-joe-kuo-6.21201" (S. Joe, F. Y. Kuo, SIAM J. Sci. Comput. 30, 2008):
//
//   d  s  a  m_1 .. m_s
//   2  1  0  1
//   3  2  1  1 3
//   4  3  1  1 3 1
//   5  3  2  1 1 1
//
// Dimension 1 is the van der Corput sequence (all m_k = 1).

namespace flextune::data {

std::string design_name(DesignKind kind) {
  switch (kind) {
    case DesignKind::lhs:
      return "lhs";
    case DesignKind::sobol:
      return "sobol";
    case DesignKind::random:
      return "random";
  }
  return "?";
}

DesignKind parse_design(const std::string& name) {
  if (name == "lhs") return DesignKind::lhs;
  if (name == "sobol") return DesignKind::sobol;
  if (name == "random") return DesignKind::random;
  throw std::invalid_argument("unknown design '" + name + "' (expected lhs, sobol or random)");
}

// ---- Rng: MT19937-64 as specified in [rand.predef] (10000th output 9981545732273789042).
Rng::Rng(std::uint64_t seed) : index_(312) {
  state_[0] = seed;
  for (int i = 1; i < 312; ++i) {
    state_[i] = 6364136223846793005ULL * (state_[i - 1] ^ (state_[i - 1] >> 62)) +
                static_cast<std::uint64_t>(i);
  }
}

std::uint64_t Rng::next() {
  constexpr std::uint64_t upper = 0xFFFFFFFF80000000ULL, lower = 0x7FFFFFFFULL;
  if (index_ >= 312) {
    for (int i = 0; i < 312; ++i) {
      const std::uint64_t x = (state_[i] & upper) | (state_[(i + 1) % 312] & lower);
      std::uint64_t xa = x >> 1;
      if (x & 1ULL) xa ^= 0xB5026F5AA96619E9ULL;
      state_[i] = state_[(i + 156) % 312] ^ xa;
    }
    index_ = 0;
  }
  std::uint64_t y = state_[index_++];
  y ^= (y >> 29) & 0x5555555555555555ULL;
  y ^= (y << 17) & 0x71D67FFFEDA60000ULL;
  y ^= (y << 37) & 0xFFF7EEE000000000ULL;
  y ^= y >> 43;
  return y;
}

double Rng::uniform() {
  return static_cast<double>(next() >> 11) * 0x1.0p-53;
}

std::uint64_t Rng::below(std::uint64_t n) {
  if (n == 0) throw std::invalid_argument("Rng::below(0)");
  // Rejection sampling: accept only the largest multiple of n that fits.
  const std::uint64_t limit =
      std::numeric_limits<std::uint64_t>::max() - std::numeric_limits<std::uint64_t>::max() % n;
  std::uint64_t x = next();
  while (x >= limit) x = next();
  return x % n;
}

namespace {

constexpr int kBits = 32;

struct SobolDimension {
  int s;
  unsigned a;
  unsigned m[3];
};
constexpr SobolDimension kJoeKuo[kSobolMaxDimensions - 1] = {
    {1, 0, {1, 0, 0}}, {2, 1, {1, 3, 0}}, {3, 1, {1, 3, 1}}, {3, 2, {1, 1, 1}}};

// Direction numbers v_k = m_k 2^(32-k), k = 1..32, for one dimension (0-based `dim`).
std::vector<std::uint32_t> direction_numbers(std::size_t dim) {
  std::vector<std::uint32_t> v(kBits);
  if (dim == 0) {
    for (int k = 0; k < kBits; ++k) v[k] = 1U << (kBits - 1 - k);
    return v;
  }
  const SobolDimension& p = kJoeKuo[dim - 1];
  std::vector<std::uint64_t> m(kBits);
  for (int k = 0; k < p.s; ++k) m[k] = p.m[k];
  // Bratley–Fox recurrence: m_k = 2a_1 m_{k-1} ^ 4a_2 m_{k-2} ^ … ^ 2^s m_{k-s} ^ m_{k-s}.
  for (int k = p.s; k < kBits; ++k) {
    std::uint64_t value = m[k - p.s] ^ (m[k - p.s] << p.s);
    for (int j = 1; j < p.s; ++j) {
      const unsigned a_j = (p.a >> (p.s - 1 - j)) & 1U;
      if (a_j) value ^= m[k - j] << j;
    }
    m[k] = value;
  }
  for (int k = 0; k < kBits; ++k) v[k] = static_cast<std::uint32_t>(m[k] << (kBits - 1 - k));
  return v;
}

// Index of the lowest zero bit of i (Gray-code update position).
int lowest_zero_bit(std::uint64_t i) {
  int c = 0;
  while (i & 1ULL) {
    i >>= 1;
    ++c;
  }
  return c;
}

std::vector<std::vector<std::uint32_t>> sobol_integers(std::size_t n, std::size_t dims,
                                                       std::size_t first) {
  if (dims == 0 || dims > kSobolMaxDimensions) {
    throw std::invalid_argument("Sobol' design supports 1.." + std::to_string(kSobolMaxDimensions) +
                                " dimensions, got " + std::to_string(dims));
  }
  if (first + n > (std::size_t{1} << kBits)) {
    throw std::invalid_argument("Sobol' design: at most 2^32 points");
  }
  std::vector<std::vector<std::uint32_t>> v(dims);
  for (std::size_t d = 0; d < dims; ++d) v[d] = direction_numbers(d);
  std::vector<std::uint32_t> x(dims, 0);
  // Point i in Gray-code order is the XOR of v_k over the set bits of gray(i) = i ^ (i >> 1).
  const std::uint64_t g = first ^ (first >> 1);
  for (int k = 0; k < kBits; ++k) {
    if ((g >> k) & 1ULL) {
      for (std::size_t d = 0; d < dims; ++d) x[d] ^= v[d][k];
    }
  }
  std::vector<std::vector<std::uint32_t>> points;
  points.reserve(n);
  for (std::size_t i = first; i < first + n; ++i) {
    points.push_back(x);
    const int c = lowest_zero_bit(i);
    for (std::size_t d = 0; d < dims; ++d) x[d] ^= v[d][c];
  }
  return points;
}

std::vector<std::vector<double>> latin_hypercube(std::size_t n, std::size_t dims, Rng& rng) {
  std::vector<std::vector<double>> points(n, std::vector<double>(dims));
  std::vector<std::size_t> perm(n);
  for (std::size_t d = 0; d < dims; ++d) {
    std::iota(perm.begin(), perm.end(), std::size_t{0});
    for (std::size_t i = n - 1; i > 0; --i) std::swap(perm[i], perm[rng.below(i + 1)]);
    for (std::size_t i = 0; i < n; ++i) {
      points[i][d] = (static_cast<double>(perm[i]) + rng.uniform()) / static_cast<double>(n);
    }
  }
  return points;
}

double min_squared_distance(const std::vector<std::vector<double>>& p) {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < p.size(); ++i) {
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      double s = 0;
      for (std::size_t d = 0; d < p[i].size(); ++d) s += (p[i][d] - p[j][d]) * (p[i][d] - p[j][d]);
      best = std::min(best, s);
    }
  }
  return best;
}

}  // namespace

std::vector<std::vector<double>> sobol_points(std::size_t n, std::size_t dims, std::size_t first) {
  const auto ints = sobol_integers(n, dims, first);
  std::vector<std::vector<double>> out(n, std::vector<double>(dims));
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t d = 0; d < dims; ++d) out[i][d] = ints[i][d] * 0x1.0p-32;
  }
  return out;
}

std::vector<std::vector<double>> unit_design(DesignKind kind, std::size_t n, std::size_t dims,
                                             std::uint64_t seed) {
  if (n == 0) throw std::invalid_argument("a design needs n > 0 points");
  if (dims == 0) throw std::invalid_argument("a design needs at least one dimension");
  Rng rng(seed);
  switch (kind) {
    case DesignKind::random: {
      std::vector<std::vector<double>> points(n, std::vector<double>(dims));
      for (auto& p : points) {
        for (auto& x : p) x = rng.uniform();
      }
      return points;
    }
    case DesignKind::sobol: {
      std::vector<std::uint32_t> shift(dims);
      for (auto& s : shift) s = static_cast<std::uint32_t>(rng.next() >> 32);
      auto ints = sobol_integers(n, dims, 0);
      std::vector<std::vector<double>> out(n, std::vector<double>(dims));
      for (std::size_t i = 0; i < n; ++i) {
        for (std::size_t d = 0; d < dims; ++d) out[i][d] = (ints[i][d] ^ shift[d]) * 0x1.0p-32;
      }
      return out;
    }
    case DesignKind::lhs: {
      // Among several Latin hypercubes keep the one whose closest pair is farthest apart
      // (maximin): plain LHS stratifies each axis but can leave holes in 5-D. The number
      // of candidates keeps the O(n²) distance check under ~2e7 pair evaluations.
      const double pairs = 0.5 * static_cast<double>(n) * static_cast<double>(n);
      const int candidates = static_cast<int>(std::clamp(2e7 / std::max(pairs, 1.0), 1.0, 20.0));
      std::vector<std::vector<double>> best;
      double best_distance = -1;
      for (int c = 0; c < candidates; ++c) {
        auto points = latin_hypercube(n, dims, rng);
        const double dist = candidates > 1 ? min_squared_distance(points) : 0.0;
        if (dist > best_distance) {
          best_distance = dist;
          best = std::move(points);
        }
      }
      return best;
    }
  }
  throw std::invalid_argument("unknown design kind");
}

}  // namespace flextune::data
