// A data set: rows of named inputs (a Domain), the criterion, and the stable flag, as
// stored in CSV with a JSON sidecar (<file>.meta.json) holding its provenance. This
// header knows nothing of the arm, so the surrogate can learn from any such table.
//
// CSV columns: the domain's names (for the arm theta_ref_deg,payload_kg,kp,kd,kvc),
// then criterion,stable, then the metric columns if recorded (named by sim::metric_name:
// integral_delta_sq, ..., peak_tip_deflection_m, every DESIGN §9 metric but the criterion),
// then any others (flextune writes index, the design index, and reason, why an unstable run
// ended: diverged, or the solver failed). Unstable rows are kept: criterion "inf", stable 0.
// A failed evaluation (its wall-clock limit passed) is a third state: criterion "nan",
// stable 0, reason "failed: ..." (kFailedPrefix); kept so that a resume does not recompute
// it unless asked (GenerateOptions::retry_failed), and never trained on.
//
// Format version 2 (the sidecar's format_version) added the metric columns and the actuator
// limit: a flextune of version 1 would have resumed such a file with runs that record
// neither (its resume check does not know the fields), so version 2 files are refused there.
// Version 1 files still load, as version 2 without metrics and without saturation (version
// 1 had neither option).
#pragma once

#include <flextune/data/domain.hpp>

#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace flextune::data {

/// The reason of a failed row (an evaluation that did not finish, e.g. past its wall-clock
/// limit) starts with this; such a row has criterion NaN and stable 0.
inline constexpr std::string_view kFailedPrefix = "failed: ";

/// Version written into a data set's sidecar; version 1 is read as well.
inline constexpr int kDatasetFormatVersion = 2;
/// flextune's version, recorded in provenance (the project's CMake version).
inline constexpr const char* kFlextuneVersion = "0.1.0";

struct Dataset {
  Domain domain;                            ///< names and ranges of the inputs
  std::vector<std::vector<double>> inputs;  ///< one row per pattern, domain.size() values
  std::vector<double> criterion;            ///< +inf where unstable, NaN where failed
  std::vector<char> stable;                 ///< 1 stable, 0 diverged or failed
  std::vector<std::int64_t> index;          ///< design index per row (-1 when unknown)
  /// Per row: "" when stable, else why the run ended ("" when unknown: files written
  /// before the column existed, or tables assembled by hand). Empty vector: none known.
  std::vector<std::string> reason;
  /// Metric columns (sim::metric_name names, in column order; empty when not recorded) and
  /// their values, metric_values[m][row]. A stable row holds a number >= 0, +inf only for
  /// settling_time_s (not settled) and rise_time_s (90 % never reached); an unstable row
  /// holds what its run had up to the divergence (any number, inf or NaN), which trainers
  /// must not read as a value of the metric.
  std::vector<std::string> metric_names;
  std::vector<std::vector<double>> metric_values;
  /// The sidecar, in the current format (upgraded_provenance): format_version, design, seed,
  /// n, domain, plant, law, t_final_s, metrics, u_max_V, flextune_version, ... Empty object
  /// when the CSV had no sidecar.
  nlohmann::json provenance = nlohmann::json::object();
  std::string source;  ///< file name, for messages and provenance

  std::size_t size() const { return inputs.size(); }
  std::size_t stable_count() const;
  /// Row r is a failed evaluation (criterion NaN, reason kFailedPrefix ...): neither stable
  /// nor unstable, never a training pattern.
  bool failed(std::size_t r) const;
  std::size_t failed_count() const;
  /// Rows that are neither stable nor failed: the runs that diverged.
  std::size_t unstable_count() const { return size() - stable_count() - failed_count(); }
  /// Rows the sidecar promises (n, or a shard's rows) minus rows present; 0 without a
  /// sidecar.
  std::size_t missing_rows() const;
  /// The values of the metric column `name` (one per row), or nullptr when there is none.
  const std::vector<double>* metric_column(std::string_view name) const;
};

/// The data set's rows `rows` (indices, in that order) with every column of theirs; the
/// domain, metric names, provenance and source as they are.
Dataset select_rows(const Dataset& data, const std::vector<std::size_t>& rows);
/// The data set without its failed rows (the trainers' view: a failed evaluation says
/// nothing about the map learnt).
Dataset without_failed(const Dataset& data);

/// A sidecar as the current format has it: a version-1 sidecar gains metrics [] and
/// u_max_V null (version 1 recorded neither, and had neither) and format_version 2; a
/// version-2 one (or anything else) is returned as it is.
nlohmann::json upgraded_provenance(const nlohmann::json& sidecar);

/// Sidecar path of a data set file: "<path>.meta.json".
std::filesystem::path sidecar_path(const std::filesystem::path& csv_path);

/// CSV text of a data set (rows in the given order).
std::string format_dataset_csv(const Dataset& data);

/// Writes the CSV atomically, and the sidecar (provenance) atomically before it.
void save_dataset(const Dataset& data, const std::filesystem::path& csv_path);

/// Reads a data set. Input columns: the sidecar's domain names if there is a sidecar,
/// else `default_names` (by default the arm's five). The domain: the sidecar's, else the
/// bounding box of the rows. Metric columns: every column named by a metric (other than
/// criterion), and each one the sidecar's `metrics` lists must be there. Every row is
/// checked: finite inputs inside the domain, criterion a number ≥ 0 or inf, stable 0 or 1,
/// stable rows finite, unstable rows inf, metrics as Dataset::metric_values says. Errors
/// (std::invalid_argument) name the file, line and column.
Dataset load_dataset(const std::filesystem::path& csv_path,
                     const std::vector<std::string>& default_names = Domain::arm_default().names());
/// The same from CSV text and an optional sidecar (null: none).
Dataset parse_dataset(
    const std::string& csv_text, const nlohmann::json& sidecar, const std::string& source,
    const std::vector<std::string>& default_names = Domain::arm_default().names());

}  // namespace flextune::data
