#include <flextune/archive/report.hpp>
#include <flextune/archive/run_result.hpp>
#include <flextune/io/csv.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>

namespace flextune::archive {

ArchiveSummary summarize(const Archive& a) {
  ArchiveSummary s;
  s.path = a.path().string();
  s.exists = a.exists();
  if (!s.exists) {
    std::error_code error;
    const std::filesystem::path folder = a.path().parent_path();
    s.folder_exists = folder.empty() || std::filesystem::is_directory(folder, error);
  }
  s.records = a.size();
  s.corrupt_records = a.corrupt_records();
  s.foreign_records = a.foreign_records();
  s.duplicate_records = a.duplicate_records();
  s.scan_stopped = a.scan_stopped();
  s.file_bytes = a.file_bytes();
  s.max_bytes = a.max_bytes();
  s.torn_tail_bytes = a.torn_tail_bytes();
  std::map<std::pair<std::string, std::string>, long> groups;
  for (const auto& [key, result] : a.records()) ++groups[{plant_text(key.arm), key.law}];
  for (const auto& [g, n] : groups) s.groups.push_back({g.first, g.second, n});
  std::stable_sort(s.groups.begin(), s.groups.end(),
                   [](const auto& x, const auto& y) { return x.records > y.records; });
  return s;
}

std::string ArchiveSummary::text() const {
  std::ostringstream out;
  char size[96];
  std::snprintf(size, sizeof size, "%.2f MiB of a %.0f MiB cap",
                static_cast<double>(file_bytes) / (1 << 20),
                static_cast<double>(max_bytes) / (1 << 20));
  out << "archive: " << path;
  if (!exists) {
    out << (folder_exists ? " (no such file yet)"
                          : " (no such file, and its folder does not exist: no command can "
                            "create it there)");
  }
  out << "\n";
  out << "records: " << records << " (" << size << ")\n";
  if (corrupt_records > 0) out << "corrupt records skipped: " << corrupt_records << "\n";
  if (foreign_records > 0) {
    out << "records of another flextune version (kept, not used): " << foreign_records << "\n";
  }
  if (duplicate_records > 0) out << "duplicate records: " << duplicate_records << "\n";
  if (scan_stopped) {
    out << "not read (the scan stopped): " << torn_tail_bytes << " bytes\n";
  } else if (torn_tail_bytes > 0) {
    out << "torn tail ignored: " << torn_tail_bytes << " bytes\n";
  }
  if (!groups.empty()) out << "by plant and law:\n";
  for (const auto& g : groups) {
    char line[64];
    std::snprintf(line, sizeof line, "  %8ld  %-11s ", g.records, g.law.c_str());
    out << line << g.plant << "\n";
  }
  return out.str();
}

nlohmann::json ArchiveSummary::to_json() const {
  nlohmann::json groups_json = nlohmann::json::array();
  for (const auto& g : groups) {
    groups_json.push_back({{"plant", g.plant}, {"law", g.law}, {"records", g.records}});
  }
  return {{"path", path},
          {"exists", exists},
          {"records", records},
          {"file_bytes", file_bytes},
          {"max_bytes", max_bytes},
          {"corrupt_records", corrupt_records},
          {"foreign_records", foreign_records},
          {"duplicate_records", duplicate_records},
          {"torn_tail_bytes", torn_tail_bytes},
          {"scan_stopped", scan_stopped},
          {"groups", groups_json}};
}

std::string export_csv(const Archive& a) {
  io::CsvTable t;
  bool header = false;
  for (const auto& [key, result] : a.records()) {
    auto columns = key_columns(key);
    for (auto& c : result_columns(result)) columns.push_back(std::move(c));
    if (!header) {
      for (const auto& c : columns) t.header.push_back(c.first);
      header = true;
    }
    std::vector<std::string> row;
    for (auto& c : columns) {
      std::replace(c.second.begin(), c.second.end(), ',', ';');
      std::replace(c.second.begin(), c.second.end(), '\n', ' ');
      row.push_back(std::move(c.second));
    }
    t.rows.push_back(std::move(row));
  }
  if (!header) {  // an empty archive still has the columns
    RunKey k;
    for (const auto& c : key_columns(k)) t.header.push_back(c.first);
    for (const auto& c : result_columns(sim::SimulationResult{})) t.header.push_back(c.first);
  }
  return io::format_csv(t);
}

}  // namespace flextune::archive
