// What `flextune archive list` and `export` show: a summary by plant and law, and every
// record as a CSV row (all key fields, then the result's).
#pragma once

#include <flextune/archive/archive.hpp>

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace flextune::archive {

struct ArchiveSummary {
  std::string path;
  bool exists = false;
  /// When the file does not exist: whether its folder does (no command can create an
  /// archive in a missing folder: a mistyped path says so when listed).
  bool folder_exists = true;
  long records = 0, corrupt_records = 0;
  long foreign_records = 0, duplicate_records = 0;  ///< Archive's counts of the same names
  std::uint64_t file_bytes = 0, max_bytes = 0, torn_tail_bytes = 0;
  bool scan_stopped = false;  ///< the tail was not read (Archive::scan_stopped)
  struct Group {
    std::string plant, law;  ///< plant_text(), control::make_law name
    long records = 0;
  };
  std::vector<Group> groups;  ///< most records first, then by plant and law

  std::string text() const;
  nlohmann::json to_json() const;
};

ArchiveSummary summarize(const Archive& archive);

/// One row per record, oldest first: key_columns() then result_columns(); a comma in a
/// result's reason becomes ';' (the project's CSV has no quoting).
std::string export_csv(const Archive& archive);

}  // namespace flextune::archive
