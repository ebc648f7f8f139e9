// FNV-1a, 64 bit (offset basis 0xcbf29ce484222325, prime 0x100000001b3): a hash that is
// the same on every platform and build, for names that must stay stable (cache folders,
// per-name seeds). Written here rather than taken from a library: no hash library is among
// the dependencies, and std::hash may differ between builds and standard libraries.
#pragma once

#include <cstdint>
#include <string_view>

namespace flextune::util {

inline std::uint64_t fnv1a_64(std::string_view bytes) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (const char c : bytes) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001b3ULL;
  }
  return h;
}

}  // namespace flextune::util
