// Generating with record_metrics and an actuator limit: each row's metric columns are the
// simulator's own values for that point (an independent run here), the limit acts in the
// plant, both are recorded in the sidecar, a resume keeps the columns, and a resume with
// another record_metrics or u_max is refused naming the field.
#include <flextune/control/law.hpp>
#include <flextune/data/generate.hpp>
#include <flextune/io/atomic_file.hpp>
#include <flextune/io/json_file.hpp>
#include <flextune/sim/metric.hpp>

#include "check.hpp"

#include <unistd.h>
#include <cmath>
#include <filesystem>
#include <limits>

using namespace flextune;
using namespace flextune::data;
namespace fs = std::filesystem;

namespace {

// One oracle run at design point x, every metric observed, as the generator should do it.
sim::Criteria simulate_point(const std::vector<double>& x, double u_max_V) {
  plant::ArmParams params;
  params.payload_mass_kg = x[1];
  const plant::ArmModel model = plant::build_arm(params);
  const auto law = control::make_law("mpid", control::Gains{x[2], x[3], x[4]});
  sim::SimulationOptions so;
  so.theta_ref_rad = x[0] * 3.14159265358979323846 / 180.0;
  so.max_abs_command_V = u_max_V;
  so.time_domain_metrics = true;
  so.secondary_criteria = true;
  return sim::simulate(model, *law, so).criteria;
}

}  // namespace

int main() {
  const fs::path dir =
      fs::temp_directory_path() / ("flextune_gen_metrics_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const double inf = std::numeric_limits<double>::infinity();

  GenerateOptions o;
  o.n = 10;
  o.seed = 7;
  o.threads = 2;
  o.record_metrics = true;
  o.out = dir / "m.csv";
  const Dataset d = generate(o);
  CHECK(d.size() == 10);
  CHECK(d.metric_names.size() == 10);
  CHECK(d.metric_names.front() == "integral_delta_sq");
  CHECK(d.metric_names.back() == "peak_tip_deflection_m");
  CHECK(d.provenance["metrics"].size() == 10);
  CHECK(d.provenance["u_max_V"].is_null());
  // Every metric of two rows against an independent run of the same point.
  for (std::size_t row : {std::size_t{0}, std::size_t{7}}) {
    const sim::Criteria c = simulate_point(d.inputs[row], inf);
    CHECK(d.criterion[row] == c.criterion);
    for (std::size_t m = 0; m < d.metric_names.size(); ++m) {
      const double expected = sim::metric_value(c, sim::parse_metric(d.metric_names[m]));
      CHECK(d.metric_values[m][row] == expected);
    }
  }
  // The file holds the same, and loads back.
  const Dataset back = load_dataset(o.out);
  CHECK(back.metric_names == d.metric_names);
  CHECK(back.metric_values == d.metric_values);

  // A resume of a file with rows missing keeps the metric columns: the file comes out as
  // an uninterrupted run wrote it.
  {
    const std::string full = io::read_file(o.out);
    Dataset part = back;
    part.criterion.resize(6);
    part.inputs.resize(6);
    part.stable.resize(6);
    part.index.resize(6);
    part.reason.resize(6);
    for (auto& column : part.metric_values) column.resize(6);
    save_dataset(part, o.out);
    GenerateSummary s;
    (void)generate(o, {}, &s);
    CHECK(s.resumed_rows == 6 && s.computed_rows == 4);
    CHECK(io::read_file(o.out) == full);
  }

  // A resume with other settings is refused, naming the field.
  {
    GenerateOptions other = o;
    other.record_metrics = false;
    CHECK_THROWS_WITH(generate(other), "cannot resume: 'metrics' is [\"integral_delta_sq\",");
    other = o;
    other.max_abs_command_V = 300;
    CHECK_THROWS_WITH(generate(other), "cannot resume: 'u_max_V' is null there but 300.0");
  }

  // The actuator limit acts in the plant: peak |u| is the limit where Kp θref exceeds it,
  // and the runs differ from unsaturated ones.
  {
    GenerateOptions s = o;
    s.out = dir / "saturated.csv";
    s.max_abs_command_V = 100;
    const Dataset sat = generate(s);
    CHECK(sat.provenance["u_max_V"] == 100.0);
    CHECK(load_dataset(s.out).provenance["u_max_V"] == 100.0);
    const std::vector<double>* peak = sat.metric_column("peak_abs_command_V");
    CHECK(peak != nullptr);
    std::size_t limited = 0;
    for (std::size_t r = 0; r < sat.size() && peak; ++r) {
      CHECK((*peak)[r] <= 100.0);
      const double kp_theta = sat.inputs[r][2] * sat.inputs[r][0] * 3.14159265358979323846 / 180;
      if (kp_theta > 100) {
        ++limited;
        CHECK((*peak)[r] == 100.0);
        CHECK(sat.criterion[r] != d.criterion[r]);
      }
    }
    CHECK(limited >= 5);
    // Exactly the run the simulator makes with the limit.
    const sim::Criteria c = simulate_point(sat.inputs[3], 100);
    CHECK(sat.criterion[3] == (sat.stable[3] ? c.criterion : inf));
    CHECK(sat.metric_column("overshoot_percent")->at(3) == c.overshoot_percent);
    // A resume without the limit is refused.
    s.max_abs_command_V = inf;
    CHECK_THROWS_WITH(generate(s), "cannot resume: 'u_max_V' is 100.0 there but null");
  }

  // A version-1 sidecar (no metrics, no limit recorded) resumes a run that has neither, and
  // is refused for one that records metrics.
  {
    GenerateOptions plain = o;
    plain.record_metrics = false;
    plain.out = dir / "v1.csv";
    (void)generate(plain);
    nlohmann::json meta = io::read_json_file(sidecar_path(plain.out));
    meta["format_version"] = 1;
    meta.erase("metrics");
    meta.erase("u_max_V");
    io::write_json_file(sidecar_path(plain.out), meta);
    GenerateSummary s;
    (void)generate(plain, {}, &s);
    CHECK(s.resumed_rows == 10 && s.computed_rows == 0);
    CHECK(io::read_json_file(sidecar_path(plain.out))["format_version"] == 2);
    io::write_json_file(sidecar_path(plain.out), meta);
    GenerateOptions with = plain;
    with.record_metrics = true;
    CHECK_THROWS_WITH(generate(with), "cannot resume: 'metrics' is [] there");
  }

  // Bad options name the field.
  {
    GenerateOptions bad = o;
    bad.out.clear();
    bad.max_abs_command_V = 0;
    CHECK_THROWS_WITH(generate(bad), "max_abs_command_V = 0: must be > 0");
    bad.max_abs_command_V = std::nan("");
    CHECK_THROWS_WITH(generate(bad), "max_abs_command_V = nan: must be > 0");
    bad = o;
    bad.out.clear();
    bad.domain.variables[0].lower = 0;
    CHECK_THROWS_WITH(generate(bad), "domain theta_ref_deg [0, 25]: must not contain 0");
    bad.record_metrics = false;
    CHECK(generate(bad).size() == 10);  // without metrics a zero step is a valid task
  }
  fs::remove_all(dir);
  return flextune_test::report();
}
