#include <flextune/data/dataset.hpp>

#include <flextune/data/shard.hpp>
#include <flextune/io/atomic_file.hpp>
#include <flextune/io/csv.hpp>
#include <flextune/io/json_file.hpp>
#include <flextune/sim/metric.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>

namespace flextune::data {

std::size_t Dataset::stable_count() const {
  return static_cast<std::size_t>(std::count(stable.begin(), stable.end(), 1));
}

bool Dataset::failed(std::size_t r) const {
  return r < criterion.size() && std::isnan(criterion[r]);
}

std::size_t Dataset::failed_count() const {
  return static_cast<std::size_t>(
      std::count_if(criterion.begin(), criterion.end(), [](double c) { return std::isnan(c); }));
}

Dataset select_rows(const Dataset& d, const std::vector<std::size_t>& rows) {
  Dataset out = d;
  out.inputs.clear();
  out.criterion.clear();
  out.stable.clear();
  out.index.clear();
  out.reason.clear();
  for (auto& column : out.metric_values) column.clear();
  for (const std::size_t r : rows) {
    out.inputs.push_back(d.inputs[r]);
    out.criterion.push_back(d.criterion[r]);
    out.stable.push_back(d.stable[r]);
    if (r < d.index.size()) out.index.push_back(d.index[r]);
    if (r < d.reason.size()) out.reason.push_back(d.reason[r]);
    for (std::size_t m = 0; m < d.metric_values.size(); ++m) {
      out.metric_values[m].push_back(d.metric_values[m][r]);
    }
  }
  return out;
}

Dataset without_failed(const Dataset& d) {
  if (d.failed_count() == 0) return d;
  std::vector<std::size_t> kept;
  for (std::size_t r = 0; r < d.size(); ++r) {
    if (!d.failed(r)) kept.push_back(r);
  }
  return select_rows(d, kept);
}

std::size_t Dataset::missing_rows() const {
  if (!provenance.is_object() || !provenance.contains("n") || !provenance["n"].is_number_integer())
    return 0;
  auto n = provenance["n"].get<std::int64_t>();
  // A part of a sharded run promises its own rows only.
  if (provenance.contains("shard")) {
    const Shard s = shard_of(provenance, source);
    n = static_cast<std::int64_t>(s.end(static_cast<std::size_t>(n)) -
                                  s.first(static_cast<std::size_t>(n)));
  }
  return n > static_cast<std::int64_t>(size()) ? static_cast<std::size_t>(n) - size() : 0;
}

const std::vector<double>* Dataset::metric_column(std::string_view name) const {
  for (std::size_t m = 0; m < metric_names.size() && m < metric_values.size(); ++m) {
    if (metric_names[m] == name) return &metric_values[m];
  }
  return nullptr;
}

nlohmann::json upgraded_provenance(const nlohmann::json& sidecar) {
  if (!sidecar.is_object() || !sidecar.contains("format_version") ||
      sidecar["format_version"] != 1) {
    return sidecar;
  }
  nlohmann::json p = sidecar;
  p["format_version"] = 2;
  if (!p.contains("metrics")) p["metrics"] = nlohmann::json::array();
  if (!p.contains("u_max_V")) p["u_max_V"] = nullptr;
  return p;
}

std::filesystem::path sidecar_path(const std::filesystem::path& csv_path) {
  return csv_path.string() + ".meta.json";
}

namespace {

// Stable runs have every metric finite, except these two, which are +inf by definition
// when the run does not settle or never reaches 90 % of the step (sim::Criteria).
bool may_be_infinite(sim::Metric m) {
  return m == sim::Metric::settling_time_s || m == sim::Metric::rise_time_s;
}

// The CSV has no quoting: a reason keeps its words, with ',' and line breaks replaced.
std::string csv_field(std::string text) {
  for (char& c : text) {
    if (c == ',') c = ';';
    if (c == '\n' || c == '\r') c = ' ';
  }
  return text;
}

}  // namespace

std::string format_dataset_csv(const Dataset& data) {
  // The design index is written when every row has one (generated data sets); a table
  // assembled otherwise has none, and no placeholder is invented for it.
  const bool with_index =
      data.index.size() == data.size() &&
      std::all_of(data.index.begin(), data.index.end(), [](std::int64_t i) { return i >= 0; });
  const bool with_reason = data.reason.size() == data.size();
  if (data.metric_values.size() != data.metric_names.size()) {
    throw std::invalid_argument("data set: " + std::to_string(data.metric_names.size()) +
                                " metric names but " + std::to_string(data.metric_values.size()) +
                                " metric columns");
  }
  for (std::size_t m = 0; m < data.metric_names.size(); ++m) {
    if (data.metric_values[m].size() != data.size()) {
      throw std::invalid_argument("data set: metric column '" + data.metric_names[m] + "' has " +
                                  std::to_string(data.metric_values[m].size()) + " values for " +
                                  std::to_string(data.size()) + " rows");
    }
  }
  io::CsvTable table;
  table.header = data.domain.names();
  table.header.insert(table.header.end(), {"criterion", "stable"});
  table.header.insert(table.header.end(), data.metric_names.begin(), data.metric_names.end());
  if (with_index) table.header.push_back("index");
  if (with_reason) table.header.push_back("reason");
  table.rows.reserve(data.size());
  for (std::size_t r = 0; r < data.size(); ++r) {
    std::vector<std::string> row;
    row.reserve(table.header.size());
    for (double x : data.inputs[r]) row.push_back(io::format_number(x));
    row.push_back(io::format_number(data.criterion[r]));
    row.push_back(data.stable[r] ? "1" : "0");
    for (const auto& column : data.metric_values) row.push_back(io::format_number(column[r]));
    if (with_index) row.push_back(std::to_string(data.index[r]));
    if (with_reason) row.push_back(csv_field(data.reason[r]));
    table.rows.push_back(std::move(row));
  }
  return io::format_csv(table);
}

void save_dataset(const Dataset& data, const std::filesystem::path& csv_path) {
  if (data.provenance.is_object() && !data.provenance.empty()) {
    io::write_json_file(sidecar_path(csv_path), data.provenance);
  }
  io::write_file_atomically(csv_path, format_dataset_csv(data));
}

Dataset parse_dataset(const std::string& csv_text, const nlohmann::json& sidecar,
                      const std::string& source, const std::vector<std::string>& default_names) {
  Dataset data;
  data.source = source;
  const io::CsvTable table = io::parse_csv(csv_text, source);
  std::vector<std::string> names = default_names;
  const bool have_sidecar = sidecar.is_object() && !sidecar.empty();
  if (have_sidecar) {
    const std::string what = source + " sidecar";
    if (!sidecar.contains("format_version") || !sidecar["format_version"].is_number_integer() ||
        upgraded_provenance(sidecar)["format_version"] != kDatasetFormatVersion) {
      throw std::invalid_argument(what + ": format_version must be 1 or " +
                                  std::to_string(kDatasetFormatVersion) + ", got " +
                                  (sidecar.contains("format_version")
                                       ? sidecar["format_version"].dump()
                                       : std::string("none")));
    }
    if (!sidecar.contains("input_names") || !sidecar["input_names"].is_array()) {
      throw std::invalid_argument(what + ": missing 'input_names' array");
    }
    names.clear();
    for (const auto& n : sidecar["input_names"]) {
      if (!n.is_string()) throw std::invalid_argument(what + ": 'input_names' must be strings");
      names.push_back(n.get<std::string>());
    }
    if (!sidecar.contains("domain")) throw std::invalid_argument(what + ": missing 'domain'");
    data.domain = Domain::from_json(sidecar["domain"], names, what);
    data.provenance = upgraded_provenance(sidecar);
  }
  std::vector<std::size_t> input_cols;
  for (const auto& name : names) input_cols.push_back(table.column(name));
  const std::size_t c_col = table.column("criterion");
  const std::size_t s_col = table.column("stable");
  const bool has_index = table.has_column("index");
  const std::size_t i_col = has_index ? table.column("index") : 0;
  const bool has_reason = table.has_column("reason");  // absent in older files
  const std::size_t r_col = has_reason ? table.column("reason") : 0;
  // The inputs must be the first columns, in order, then criterion and stable: the
  // documented layout, which keeps files from different tools unambiguous.
  for (std::size_t k = 0; k < input_cols.size(); ++k) {
    if (input_cols[k] != k) {
      throw std::invalid_argument(source + ": column '" + names[k] + "' must be column " +
                                  std::to_string(k + 1) + " (expected header starting " +
                                  "with the inputs, then criterion,stable)");
    }
  }
  if (c_col != names.size() || s_col != names.size() + 1) {
    throw std::invalid_argument(source + ": 'criterion' and 'stable' must follow the " +
                                std::to_string(names.size()) + " input columns");
  }
  // Metric columns, by name, wherever they stand after criterion,stable (flextune writes
  // them right there).
  std::vector<std::pair<std::size_t, sim::Metric>> metric_cols;
  for (std::size_t col = s_col + 1; col < table.header.size(); ++col) {
    const auto m = sim::find_metric(table.header[col]);
    if (m && *m != sim::Metric::criterion) {
      metric_cols.emplace_back(col, *m);
      data.metric_names.push_back(table.header[col]);
    }
  }
  // The metrics the sidecar says were recorded must all be there.
  if (have_sidecar && data.provenance.contains("metrics")) {
    const auto& listed = data.provenance["metrics"];
    if (!listed.is_array()) {
      throw std::invalid_argument(source + " sidecar: 'metrics' must be an array of names");
    }
    for (const auto& name : listed) {
      if (!name.is_string()) {
        throw std::invalid_argument(source + " sidecar: 'metrics' must be an array of names");
      }
      if (!table.has_column(name.get<std::string>())) {
        throw std::invalid_argument(source + ": missing column '" + name.get<std::string>() +
                                    "' (its sidecar lists it among the recorded metrics)");
      }
    }
  }
  data.metric_values.assign(metric_cols.size(), {});
  const std::size_t n = table.rows.size();
  if (n == 0) throw std::invalid_argument(source + ": no data rows");
  std::set<std::int64_t> seen;
  for (std::size_t r = 0; r < n; ++r) {
    const std::string where = source + ": line " + std::to_string(r + 2);
    std::vector<double> x(names.size());
    for (std::size_t k = 0; k < names.size(); ++k) x[k] = table.number(r, input_cols[k]);
    const double c = table.any_number(r, c_col);
    const std::string& s_text = table.rows[r][s_col];
    if (s_text != "0" && s_text != "1") {
      throw std::invalid_argument(where + ", column 'stable': '" + s_text + "' is not 0 or 1");
    }
    const bool stable = s_text == "1";
    if (stable && !(std::isfinite(c) && c >= 0)) {
      throw std::invalid_argument(where + ", column 'criterion': a stable row needs a finite " +
                                  "criterion >= 0, got '" + table.rows[r][c_col] + "'");
    }
    const bool failed = std::isnan(c);
    if (failed &&
        !(has_reason && std::string_view(table.rows[r][r_col]).substr(0, kFailedPrefix.size()) ==
                            kFailedPrefix)) {
      throw std::invalid_argument(where + ", column 'criterion': 'nan' marks a failed " +
                                  "evaluation, whose reason must start with '" +
                                  std::string(kFailedPrefix) + "'");
    }
    if (!stable && !failed && !(std::isinf(c) && c > 0)) {
      throw std::invalid_argument(where + ", column 'criterion': an unstable row has criterion " +
                                  "inf, got '" + table.rows[r][c_col] + "'");
    }
    std::int64_t idx = -1;
    if (has_index) {
      const double v = table.number(r, i_col);
      if (v < 0 || v != std::floor(v) || v > 9e15) {
        throw std::invalid_argument(where + ", column 'index': '" + table.rows[r][i_col] +
                                    "' is not a non-negative integer");
      }
      idx = static_cast<std::int64_t>(v);
      if (!seen.insert(idx).second) {
        throw std::invalid_argument(where + ", column 'index': duplicate index " +
                                    std::to_string(idx));
      }
    }
    for (std::size_t m = 0; m < metric_cols.size(); ++m) {
      const auto [col, metric] = metric_cols[m];
      const double v = table.any_number(r, col);
      // What an unstable run left behind is kept as it is (trainers do not read it).
      if (stable && (!(v >= 0) || (std::isinf(v) && !may_be_infinite(metric)))) {
        throw std::invalid_argument(
            where + ", column '" + table.header[col] + "': a stable row needs a number >= 0" +
            (may_be_infinite(metric) ? " or inf" : "") + ", got '" + table.rows[r][col] + "'");
      }
      data.metric_values[m].push_back(v);
    }
    data.inputs.push_back(std::move(x));
    data.criterion.push_back(c);
    data.stable.push_back(stable ? 1 : 0);
    data.index.push_back(idx);
    data.reason.push_back(has_reason && !stable ? table.rows[r][r_col] : std::string());
  }
  if (!have_sidecar) {
    data.domain.variables.clear();
    for (std::size_t k = 0; k < names.size(); ++k) {
      double lo = data.inputs[0][k], hi = lo;
      for (const auto& x : data.inputs) {
        lo = std::min(lo, x[k]);
        hi = std::max(hi, x[k]);
      }
      if (!(lo < hi)) {
        throw std::invalid_argument(source + ": column '" + names[k] +
                                    "' is constant; without a sidecar the domain is the data's " +
                                    "range, which must not be empty");
      }
      data.domain.variables.push_back({names[k], lo, hi, ""});
    }
  }
  for (std::size_t r = 0; r < n; ++r) {
    std::string why;
    if (!data.domain.contains(data.inputs[r].data(), &why)) {
      throw std::invalid_argument(source + ": line " + std::to_string(r + 2) + ": " + why);
    }
  }
  return data;
}

Dataset load_dataset(const std::filesystem::path& csv_path,
                     const std::vector<std::string>& default_names) {
  const std::string text = io::read_csv_text(csv_path);
  nlohmann::json sidecar = nlohmann::json::object();
  const auto meta = sidecar_path(csv_path);
  if (std::filesystem::exists(meta)) sidecar = io::read_json_file(meta);
  return parse_dataset(text, sidecar, csv_path.string(), default_names);
}

}  // namespace flextune::data
