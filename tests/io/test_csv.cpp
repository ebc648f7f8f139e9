// io/csv against hand-written CSV text: format_csv produces exactly the expected bytes,
// parse_csv reads hand-written text (comments, CRLF, blank lines, spaces around fields)
// into the expected fields, format_number gives the shortest round-trip text, and every
// malformed input is refused naming the file, line and column.
#include <flextune/io/csv.hpp>

#include "check.hpp"

#include <cmath>
#include <limits>

using namespace flextune::io;

int main() {
  // Formatting: the expected text is written by hand, not produced by the code under test.
  {
    CsvTable t;
    t.comments = {" made by hand"};
    t.header = {"kvc", "criterion", "stable"};
    t.rows = {{format_number(0), format_number(6.24308e-3), "1"},
              {format_number(2e5), format_number(std::numeric_limits<double>::infinity()), "0"}};
    CHECK(format_csv(t) == "# made by hand\nkvc,criterion,stable\n0,0.00624308,1\n2e+05,inf,0\n");
  }
  // Shortest round-trip numbers.
  CHECK(format_number(0.1) == "0.1");
  CHECK(format_number(-2.5) == "-2.5");
  CHECK(format_number(1e-300) == "1e-300");
  // Shortest of fixed and scientific notation, as std::to_chars chooses.
  CHECK(format_number(2e5) == "2e+05");
  CHECK(format_number(123456789012345680.0) == "123456789012345680");
  CHECK(format_number(0.30000000000000004) == "0.30000000000000004");
  CHECK(format_number(-std::numeric_limits<double>::infinity()) == "-inf");
  CHECK(format_number(std::numeric_limits<double>::quiet_NaN()) == "nan");

  // Parsing hand-written text.
  {
    const CsvTable t = parse_csv(
        "#a comment\r\n theta_ref_deg , kvc,name\r\n\r\n24,8e5, run a\r\n# between rows\n"
        "-5.5,0,b\n",
        "hand.csv");
    CHECK(t.source == "hand.csv");
    CHECK(t.comments.size() == 2 && t.comments[0] == "a comment" &&
          t.comments[1] == " between rows");
    CHECK(t.header.size() == 3 && t.header[0] == "theta_ref_deg" && t.header[1] == "kvc" &&
          t.header[2] == "name");
    CHECK(t.rows.size() == 2);
    CHECK(t.rows[0][2] == "run a" && t.rows[1][2] == "b");
    CHECK(t.column("kvc") == 1);
    CHECK(t.has_column("name") && !t.has_column("kp"));
    CHECK(t.number(0, 0) == 24.0);
    CHECK(t.number(0, 1) == 800000.0);
    CHECK(t.number(1, 0) == -5.5);
    CHECK_THROWS_WITH(t.number(0, 2), "column 'name': 'run a' is not a number");
    CHECK_THROWS_WITH(t.column("kp"), "hand.csv: missing column 'kp'");
  }
  // Infinity is a number only where asked for; NaN never.
  {
    const CsvTable t = parse_csv("c\ninf\nnan\n1e999\n", "c.csv");
    CHECK(std::isinf(t.number_or_infinity(0, 0)));
    CHECK_THROWS_WITH(t.number(0, 0), "c.csv: line 2, column 'c': 'inf' is not a finite number");
    CHECK_THROWS_WITH(t.number_or_infinity(1, 0), "line 3, column 'c': 'nan' is not a number");
    CHECK_THROWS_WITH(t.number_or_infinity(2, 0), "'1e999' is not a number");  // out of range
  }
  // A trailing comma is an empty last field.
  {
    const CsvTable t = parse_csv("a,b\n1,\n", "t.csv");
    CHECK(t.rows.size() == 1 && t.rows[0].size() == 2 && t.rows[0][1].empty());
    CHECK_THROWS_WITH(t.number(0, 1), "line 2, column 'b': '' is not a number");
  }
  // Malformed inputs.
  CHECK_THROWS_WITH(parse_csv("", "e.csv"), "e.csv: empty file");
  CHECK_THROWS_WITH(parse_csv("# only a comment\n\n", "e.csv"), "empty file");
  CHECK_THROWS_WITH(parse_csv("a,a\n1,2\n", "d.csv"), "d.csv: duplicate column 'a'");
  CHECK_THROWS_WITH(parse_csv("a,,b\n", "d.csv"), "empty column name");
  CHECK_THROWS_WITH(parse_csv("a,b\n1,2\n1,2,3\n", "f.csv"),
                    "f.csv: line 3 has 3 fields, the header has 2");
  CHECK_THROWS_WITH(parse_csv("a,b\n1\n", "f.csv"), "line 2 has 1 fields");

  // A round trip of awkward numbers: the text read back is the exact double.
  {
    const double values[] = {0.1, 1.0 / 3.0, 6.02214076e23, -4.9e-324, 2.2250738585072014e-308};
    CsvTable t;
    t.header = {"x"};
    for (double v : values) t.rows.push_back({format_number(v)});
    const CsvTable back = parse_csv(format_csv(t), "rt.csv");
    for (std::size_t i = 0; i < std::size(values); ++i) CHECK(back.number(i, 0) == values[i]);
  }
  return flextune_test::report();
}
