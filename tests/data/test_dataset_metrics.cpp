// The metric columns of a data set: written where the format puts them (after
// criterion,stable, before index and reason), read back by name from text written by hand,
// inf allowed where the metric is +inf by definition, NaN only on unstable rows, and every
// malformed value refused naming the file, line and column. Files without the columns and
// version-1 sidecars still load.
#include <flextune/data/dataset.hpp>

#include "check.hpp"

#include <cmath>
#include <limits>

using namespace flextune::data;

namespace {

const double inf = std::numeric_limits<double>::infinity();

Dataset parse(const std::string& text, const nlohmann::json& sidecar = nlohmann::json::object()) {
  return parse_dataset(text, sidecar, "m.csv", {"a"});
}

const std::string kHeader = "a,criterion,stable,overshoot_percent,settling_time_s\n";

}  // namespace

int main() {
  // Written from values made here: the columns in the data set's order, right after
  // stable and before index and reason; inf and nan as the CSV spells them.
  {
    Dataset d;
    d.domain.variables = {{"a", 0.0, 1.0, ""}};
    d.inputs = {{0.25}, {0.5}, {0.75}};
    d.criterion = {0.5, 2.5, inf};
    d.stable = {1, 1, 0};
    d.index = {0, 1, 2};
    d.reason = {"", "", "diverged"};
    d.metric_names = {"settling_time_s", "overshoot_percent"};
    d.metric_values = {{2.5, inf, inf}, {0, 12.5, std::nan("")}};
    CHECK(format_dataset_csv(d) ==
          "a,criterion,stable,settling_time_s,overshoot_percent,index,reason\n"
          "0.25,0.5,1,2.5,0,0,\n"
          "0.5,2.5,1,inf,12.5,1,\n"
          "0.75,inf,0,inf,nan,2,diverged\n");
    const Dataset back = parse(format_dataset_csv(d));
    CHECK(back.metric_names == d.metric_names);
    CHECK(back.metric_values[0] == d.metric_values[0]);
    CHECK(back.metric_values[1][0] == 0 && back.metric_values[1][1] == 12.5);
    CHECK(std::isnan(back.metric_values[1][2]));
    // A column of the wrong length is refused, not written short.
    d.metric_values[1].pop_back();
    CHECK_THROWS_WITH(format_dataset_csv(d),
                      "metric column 'overshoot_percent' has 2 values for 3 rows");
  }

  // Read from text written by hand, found by name (here overshoot before settling time,
  // and an unknown column between them left alone).
  {
    const Dataset d = parse(
        "a,criterion,stable,overshoot_percent,note,settling_time_s,peak_abs_command_V,index\n"
        "0.1,0.001,1,0,x,2.618,251.3,0\n"
        "0.2,0.002,1,3.25,y,inf,300,1\n"
        "0.3,inf,0,nan,z,inf,-inf,2\n");
    CHECK((d.metric_names ==
           std::vector<std::string>{"overshoot_percent", "settling_time_s", "peak_abs_command_V"}));
    const std::vector<double>* settling = d.metric_column("settling_time_s");
    const std::vector<double>* overshoot = d.metric_column("overshoot_percent");
    const std::vector<double>* peak = d.metric_column("peak_abs_command_V");
    CHECK(settling != nullptr && overshoot != nullptr && peak != nullptr);
    if (settling && overshoot && peak) {
      CHECK((*settling)[0] == 2.618 && std::isinf((*settling)[1]) && std::isinf((*settling)[2]));
      CHECK((*overshoot)[0] == 0 && (*overshoot)[1] == 3.25 && std::isnan((*overshoot)[2]));
      CHECK((*peak)[0] == 251.3 && (*peak)[1] == 300 && (*peak)[2] == -inf);
    }
    CHECK(d.metric_column("rise_time_s") == nullptr);
    CHECK(d.metric_column("note") == nullptr);
    CHECK(d.metric_column("criterion") == nullptr);  // its own column, not a metric column
    CHECK(d.index[2] == 2);
  }

  // A file without metric columns (every file before them) has none.
  {
    const Dataset d = parse("a,criterion,stable\n0.25,1,1\n0.75,inf,0\n");
    CHECK(d.metric_names.empty() && d.metric_values.empty());
    CHECK(d.metric_column("settling_time_s") == nullptr);
    CHECK(format_dataset_csv(d) == "a,criterion,stable,reason\n0.25,1,1,\n0.75,inf,0,\n");
  }

  // Malformed values, each named with line and column.
  CHECK_THROWS_WITH(parse(kHeader + "0.1,1,1,0,2\n0.2,1,1,nan,2\n"),
                    "m.csv: line 3, column 'overshoot_percent': a stable row needs a number >= 0, "
                    "got 'nan'");
  CHECK_THROWS_WITH(parse(kHeader + "0.1,1,1,inf,2\n"),
                    "line 2, column 'overshoot_percent': a stable row needs a number >= 0, got "
                    "'inf'");
  CHECK_THROWS_WITH(parse(kHeader + "0.1,1,1,0,-1\n"),
                    "line 2, column 'settling_time_s': a stable row needs a number >= 0 or inf, "
                    "got '-1'");
  CHECK_THROWS_WITH(parse(kHeader + "0.1,1,1,0,fast\n"),
                    "line 2, column 'settling_time_s': 'fast' is not a number");
  CHECK_THROWS_WITH(parse(kHeader + "0.1,1,1,0,\n"),
                    "line 2, column 'settling_time_s': '' is not a number");
  // An unstable row keeps whatever its run had; a stable row may be unsettled (inf).
  CHECK(parse(kHeader + "0.1,1,1,0,inf\n0.2,inf,0,nan,nan\n").size() == 2);

  // The sidecar's list of recorded metrics must be there as columns.
  {
    nlohmann::json meta = {{"format_version", 2},
                           {"input_names", {"a"}},
                           {"domain", {{"a", {0.0, 1.0}}}},
                           {"metrics", {"overshoot_percent", "rise_time_s"}},
                           {"u_max_V", nullptr}};
    CHECK_THROWS_WITH(
        parse(kHeader + "0.1,1,1,0,2\n", meta),
        "m.csv: missing column 'rise_time_s' (its sidecar lists it among the recorded metrics)");
    meta["metrics"] = {"overshoot_percent", "settling_time_s"};
    const Dataset d = parse(kHeader + "0.1,1,1,0,2\n", meta);
    CHECK(d.metric_names.size() == 2);
    CHECK(d.provenance["metrics"] == meta["metrics"]);
    meta["metrics"] = "overshoot_percent";
    CHECK_THROWS_WITH(parse(kHeader + "0.1,1,1,0,2\n", meta), "'metrics' must be an array");
  }

  // A version-1 sidecar is read as version 2 without metrics and without saturation (it
  // had neither); an unknown version is refused.
  {
    nlohmann::json v1 = {{"format_version", 1},
                         {"input_names", {"a"}},
                         {"domain", {{"a", {0.0, 1.0}}}},
                         {"seed", 3}};
    const Dataset d = parse("a,criterion,stable\n0.5,1,1\n", v1);
    CHECK(d.provenance["format_version"] == 2);
    CHECK(d.provenance["metrics"] == nlohmann::json::array());
    CHECK(d.provenance.contains("u_max_V") && d.provenance["u_max_V"].is_null());
    CHECK(d.provenance["seed"] == 3);
    CHECK(upgraded_provenance(d.provenance) == d.provenance);  // version 2 stays as it is
    v1["format_version"] = 3;
    CHECK_THROWS_WITH(parse("a,criterion,stable\n0.5,1,1\n", v1),
                      "m.csv sidecar: format_version must be 1 or 2, got 3");
  }
  return flextune_test::report();
}
