#include <flextune/io/atomic_file.hpp>
#include <flextune/io/csv.hpp>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string_view>

namespace flextune::io {
namespace {

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, ',')) fields.push_back(field);
  if (!line.empty() && line.back() == ',') fields.emplace_back();
  return fields;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return {};
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

}  // namespace

std::size_t CsvTable::column(const std::string& name) const {
  const auto it = std::find(header.begin(), header.end(), name);
  if (it == header.end()) {
    throw std::invalid_argument(source + ": missing column '" + name + "'");
  }
  return static_cast<std::size_t>(it - header.begin());
}

bool CsvTable::has_column(const std::string& name) const {
  return std::find(header.begin(), header.end(), name) != header.end();
}

double CsvTable::any_number(std::size_t row, std::size_t col) const {
  const std::string& text = rows.at(row).at(col);
  double value = 0;
  const char* begin = text.data();
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(begin, end, value);
  if (text.empty() || ec != std::errc() || ptr != end) {
    throw std::invalid_argument(source + ": line " + std::to_string(row + 2) + ", column '" +
                                header.at(col) + "': '" + text + "' is not a number");
  }
  return value;
}

double CsvTable::number_or_infinity(std::size_t row, std::size_t col) const {
  const double value = any_number(row, col);
  if (std::isnan(value)) {
    throw std::invalid_argument(source + ": line " + std::to_string(row + 2) + ", column '" +
                                header.at(col) + "': '" + rows[row][col] + "' is not a number");
  }
  return value;
}

double CsvTable::number(std::size_t row, std::size_t col) const {
  const double value = number_or_infinity(row, col);
  if (!std::isfinite(value)) {
    throw std::invalid_argument(source + ": line " + std::to_string(row + 2) + ", column '" +
                                header.at(col) + "': '" + rows[row][col] +
                                "' is not a finite number");
  }
  return value;
}

CsvTable parse_csv(const std::string& text, const std::string& source) {
  CsvTable table;
  table.source = source;
  // A byte-order mark would otherwise become part of the first column's name.
  constexpr std::string_view kUtf8Bom = "\xEF\xBB\xBF";
  std::istringstream in(std::string_view(text).substr(0, 3) == kUtf8Bom ? text.substr(3) : text);
  std::string line;
  int line_number = 0, header_line = 0;
  bool have_header = false;
  while (std::getline(in, line)) {
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (!line.empty() && line[0] == '#') {
      table.comments.push_back(line.substr(1));
      continue;
    }
    if (trim(line).empty()) continue;
    std::vector<std::string> fields = split(line);
    for (auto& f : fields) f = trim(f);
    if (!have_header) {
      std::set<std::string> seen;
      for (const auto& name : fields) {
        if (name.empty()) throw std::invalid_argument(source + ": empty column name in header");
        if (!seen.insert(name).second) {
          throw std::invalid_argument(source + ": duplicate column '" + name + "'");
        }
      }
      table.header = std::move(fields);
      have_header = true;
      header_line = line_number;
      continue;
    }
    if (fields.size() != table.header.size()) {
      throw std::invalid_argument(source + ": line " + std::to_string(line_number) + " has " +
                                  std::to_string(fields.size()) + " fields, the header has " +
                                  std::to_string(table.header.size()));
    }
    table.rows.push_back(std::move(fields));
  }
  (void)header_line;
  if (!have_header) throw std::invalid_argument(source + ": empty file (no header line)");
  return table;
}

std::string read_csv_text(const std::filesystem::path& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw std::invalid_argument(path.string() + " is a directory, not a CSV file");
  }
  const std::uintmax_t bytes = std::filesystem::file_size(path, ec);
  if (!ec && bytes > kMaxCsvBytes) {
    throw std::invalid_argument(path.string() + ": " + std::to_string(bytes) +
                                " bytes, more than the " + std::to_string(kMaxCsvBytes) +
                                " a CSV may have (split or subsample it)");
  }
  return read_file(path);
}

CsvTable read_csv(const std::filesystem::path& path) {
  return parse_csv(read_csv_text(path), path.string());
}

std::string format_number(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  char buf[32];
  const auto [ptr, ec] = std::to_chars(buf, buf + sizeof buf, value);
  return std::string(buf, ptr);
}

std::string format_csv(const CsvTable& table) {
  std::string out;
  for (const auto& c : table.comments) out += "#" + c + "\n";
  for (std::size_t i = 0; i < table.header.size(); ++i) {
    out += (i ? "," : "") + table.header[i];
  }
  out += "\n";
  for (const auto& row : table.rows) {
    for (std::size_t i = 0; i < row.size(); ++i) out += (i ? "," : "") + row[i];
    out += "\n";
  }
  return out;
}

}  // namespace flextune::io
