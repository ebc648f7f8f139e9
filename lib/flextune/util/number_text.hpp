// Numbers as text, both ways: as error messages print them, and as users type them.
#pragma once

#include <charconv>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>

namespace flextune::util {

/// A number as error messages print it: ten significant digits, so the value a user
/// typed (or a computed bound) is recognisable, without the noise of full precision.
inline std::string number_text(double v) {
  std::ostringstream out;
  out.precision(10);
  out << v;
  return out.str();
}

/// The shortest text that reads back to exactly v (std::to_chars): 6.3 and 6.3000001 stay
/// apart, as two plants do, and 0.7 stays 0.7. For labels that name a value exactly.
inline std::string exact_number_text(double v) {
  char buf[32];
  const auto [ptr, ec] = std::to_chars(buf, buf + sizeof buf, v);
  return ec == std::errc() ? std::string(buf, ptr) : number_text(v);
}

/// The whole text as a double (from_chars: no locale, no leading space; a leading '+' is
/// accepted as people type it); empty when it is not a number. "inf" and "nan" parse:
/// the caller states its own rule for them.
inline std::optional<double> parse_double(std::string_view text) {
  const char* begin = text.data();
  const char* end = text.data() + text.size();
  if (begin != end && *begin == '+') ++begin;
  double value = 0;
  const auto [ptr, ec] = std::from_chars(begin, end, value);
  if (begin == end || ec != std::errc() || ptr != end) return std::nullopt;
  return value;
}

}  // namespace flextune::util
