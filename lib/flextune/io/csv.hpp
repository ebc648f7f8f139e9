// Strict CSV for data sets and predictions: a header line, comma-separated fields, no
// quoting (flextune's files hold numbers and simple names). Lines starting with '#'
// are comments. Every malformed input is an error naming the file, line and column.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace flextune::io {

struct CsvTable {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;  ///< each as long as the header
  std::vector<std::string> comments;           ///< '#' lines, without the '#'
  std::string source;                          ///< file name, for messages

  /// Index of a column; throws std::invalid_argument naming the column and the file.
  std::size_t column(const std::string& name) const;
  bool has_column(const std::string& name) const;
  /// The field as a finite number; throws std::invalid_argument naming file, line
  /// (1-based, counting the header) and column when it is text, empty, NaN or infinite.
  double number(std::size_t row, std::size_t column) const;
  /// The same but accepting "inf" (e.g. the criterion of an unstable run).
  double number_or_infinity(std::size_t row, std::size_t column) const;
  /// The same but accepting "inf" and "nan" too (what a diverged run left in a metric).
  double any_number(std::size_t row, std::size_t column) const;
};

/// Parses CSV text; `source` names it in messages. A UTF-8 byte-order mark at the start
/// (spreadsheet exports) is skipped. Throws std::invalid_argument on an empty input, a missing
/// header, duplicate column names, or a row whose field count differs from the header's.
CsvTable parse_csv(const std::string& text, const std::string& source);
/// Reads and parses a file (std::runtime_error if it cannot be read; see read_csv_text).
CsvTable read_csv(const std::filesystem::path& path);
/// The text of a CSV file to parse: std::invalid_argument when the path names a
/// directory or a file larger than kMaxCsvBytes (it would not fit in memory once
/// parsed), std::runtime_error when it cannot be read.
std::string read_csv_text(const std::filesystem::path& path);
/// 2 GiB: above the largest data set flextune dataset writes (1e7 rows of about 115
/// bytes, 1.2 GB).
inline constexpr std::uintmax_t kMaxCsvBytes = std::uintmax_t{2} << 30;

/// Formats a table (header, rows, optional comment lines first) as CSV text.
std::string format_csv(const CsvTable& table);

/// Shortest round-trip text of a double ("inf", "-inf", "nan" for the specials).
std::string format_number(double value);

}  // namespace flextune::io
