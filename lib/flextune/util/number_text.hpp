// A number as error messages print it: ten significant digits, so the value a user
// typed (or a computed bound) is recognisable, without the noise of full precision.
#pragma once

#include <sstream>
#include <string>

namespace flextune::util {

inline std::string number_text(double v) {
  std::ostringstream out;
  out.precision(10);
  out << v;
  return out.str();
}

}  // namespace flextune::util
