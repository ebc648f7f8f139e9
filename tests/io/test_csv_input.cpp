// Input files: a byte-order mark, a directory, a number beyond double range.
#include <flextune/io/csv.hpp>
#include <flextune/io/json_file.hpp>

#include "check.hpp"

#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace fs = std::filesystem;
using namespace flextune::io;

int main() {
  // A UTF-8 byte-order mark (spreadsheet exports) is not part of the first column's name.
  const CsvTable t = parse_csv("\xEF\xBB\xBFtheta_ref_deg,kvc\n24,0\n", "bom.csv");
  CHECK(t.header.size() == 2 && t.header[0] == "theta_ref_deg");
  CHECK(t.column("theta_ref_deg") == 0);
  // Only at the start: elsewhere the bytes are data (and make an odd name, kept as is).
  const CsvTable u = parse_csv(
      "a,\xEF\xBB\xBF"
      "b\n1,2\n",
      "mid.csv");
  CHECK(u.header[1] ==
        "\xEF\xBB\xBF"
        "b");

  const fs::path dir = fs::temp_directory_path() / "flextune_test_csv_input";
  fs::create_directories(dir);
  CHECK_THROWS_WITH(read_csv(dir), "flextune_test_csv_input is a directory, not a CSV file");
  CHECK_THROWS_WITH(read_json_file(dir), "flextune_test_csv_input is a directory, not a JSON file");

  // 1e999 overflows a double: the parser's out_of_range becomes bad input naming the file.
  const fs::path big = dir / "overflow.json";
  std::ofstream(big) << "{\"w\": [1e999]}\n";
  bool invalid_argument = false;
  try {
    (void)read_json_file(big);
  } catch (const std::invalid_argument& e) {
    invalid_argument = std::string(e.what()).rfind(big.string() + ": malformed JSON", 0) == 0;
  } catch (...) {
  }
  CHECK(invalid_argument);
  fs::remove_all(dir);
  return flextune_test::report();
}
