// A data set: rows of named inputs (a Domain), the criterion, and the stable flag, as
// stored in CSV with a JSON sidecar (<file>.meta.json) holding its provenance. This
// header knows nothing of the arm, so the surrogate can learn from any such table.
//
// CSV columns: the domain's names (for the arm theta_ref_deg,payload_kg,kp,kd,kvc),
// then criterion,stable, then any others (flextune writes index, the design index, and
// reason, why an unstable run ended: diverged, or the solver failed).
// Unstable rows are kept: criterion "inf", stable 0.
#pragma once

#include <flextune/data/domain.hpp>

#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace flextune::data {

/// Version written into and required from a data set's sidecar.
inline constexpr int kDatasetFormatVersion = 1;
/// flextune's version, recorded in provenance (the project's CMake version).
inline constexpr const char* kFlextuneVersion = "0.1.0";

struct Dataset {
  Domain domain;                            ///< names and ranges of the inputs
  std::vector<std::vector<double>> inputs;  ///< one row per pattern, domain.size() values
  std::vector<double> criterion;            ///< +inf where unstable
  std::vector<char> stable;                 ///< 1 stable, 0 diverged
  std::vector<std::int64_t> index;          ///< design index per row (-1 when unknown)
  /// Per row: "" when stable, else why the run ended ("" when unknown: files written
  /// before the column existed, or tables assembled by hand). Empty vector: none known.
  std::vector<std::string> reason;
  /// The sidecar: format_version, design, seed, n, domain, plant, law, flextune_version.
  /// Empty object when the CSV had no sidecar.
  nlohmann::json provenance = nlohmann::json::object();
  std::string source;  ///< file name, for messages and provenance

  std::size_t size() const { return inputs.size(); }
  std::size_t stable_count() const;
  /// Rows the sidecar promises (n) minus rows present; 0 without a sidecar.
  std::size_t missing_rows() const;
};

/// Sidecar path of a data set file: "<path>.meta.json".
std::filesystem::path sidecar_path(const std::filesystem::path& csv_path);

/// CSV text of a data set (rows in the given order).
std::string format_dataset_csv(const Dataset& data);

/// Writes the CSV atomically, and the sidecar (provenance) atomically before it.
void save_dataset(const Dataset& data, const std::filesystem::path& csv_path);

/// Reads a data set. Input columns: the sidecar's domain names if there is a sidecar,
/// else `default_names` (by default the arm's five). The domain: the sidecar's, else the
/// bounding box of the rows. Every row is checked: finite inputs inside the domain,
/// criterion a number ≥ 0 or inf, stable 0 or 1, stable rows finite, unstable rows inf.
/// Errors (std::invalid_argument) name the file, line and column.
Dataset load_dataset(const std::filesystem::path& csv_path,
                     const std::vector<std::string>& default_names = Domain::arm_default().names());
/// The same from CSV text and an optional sidecar (null: none).
Dataset parse_dataset(
    const std::string& csv_text, const nlohmann::json& sidecar, const std::string& source,
    const std::vector<std::string>& default_names = Domain::arm_default().names());

}  // namespace flextune::data
