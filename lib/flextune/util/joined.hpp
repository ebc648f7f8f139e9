// Names as messages list them: "a, b, c".
#pragma once

#include <string>
#include <vector>

namespace flextune::util {

inline std::string joined(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

}  // namespace flextune::util
