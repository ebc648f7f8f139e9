// util::number_text prints what error messages show: ten significant digits, the shortest
// form of short numbers, and the specials as words (expected texts written by hand).
#include <flextune/util/number_text.hpp>

#include "check.hpp"

#include <limits>

using flextune::util::number_text;

int main() {
  CHECK(number_text(0) == "0");
  CHECK(number_text(-1) == "-1");
  CHECK(number_text(800) == "800");
  CHECK(number_text(0.5) == "0.5");
  CHECK(number_text(1e-3) == "0.001");
  CHECK(number_text(2e6) == "2000000");
  CHECK(number_text(1e308) == "1e+308");
  CHECK(number_text(6.243084123456789e-3) == "0.006243084123");  // ten significant digits
  CHECK(number_text(1.0 / 3.0) == "0.3333333333");
  CHECK(number_text(12345678901.0) == "1.23456789e+10");
  CHECK(number_text(std::numeric_limits<double>::infinity()) == "inf");
  CHECK(number_text(-std::numeric_limits<double>::infinity()) == "-inf");
  CHECK(number_text(std::numeric_limits<double>::quiet_NaN()) == "nan");
  return flextune_test::report();
}
