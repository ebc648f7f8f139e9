// Data set files: round trip, and every malformed input refused with a message that
// names what is wrong.
#include <flextune/data/dataset.hpp>

#include "check.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

using namespace flextune::data;

namespace {

const std::string kHeader = "theta_ref_deg,payload_kg,kp,kd,kvc,criterion,stable\n";

Dataset parse(const std::string& text) {
  return parse_dataset(text, nlohmann::json::object(), "test.csv");
}

}  // namespace

int main() {
  // A good file without sidecar: the domain is the data's range.
  {
    const Dataset d = parse(kHeader +
                            "10,0.3,400,200,0,1e-4,1\n"
                            "20,0.4,700,150,9e5,inf,0\n"
                            "15,0.5,500,300,5e5,2.5e-3,1\n");
    CHECK(d.size() == 3);
    CHECK(d.stable_count() == 2);
    CHECK(std::isinf(d.criterion[1]));
    CHECK(d.domain.variables[0].lower == 10 && d.domain.variables[0].upper == 20);
    // Round trip through the writer.
    const Dataset e = parse(format_dataset_csv(d));
    CHECK(e.inputs == d.inputs);
    CHECK(e.criterion == d.criterion);
    CHECK(e.stable == d.stable);
  }
  // Extra columns after the required ones are allowed.
  CHECK(parse("theta_ref_deg,payload_kg,kp,kd,kvc,criterion,stable,note\n"
              "10,0.3,400,200,0,1e-4,1,7\n11,0.4,500,210,1,1e-4,1,8\n")
            .size() == 2);

  CHECK_THROWS_WITH(parse(""), "empty file");
  CHECK_THROWS_WITH(parse(kHeader), "no data rows");
  CHECK_THROWS_WITH(parse("theta_ref_deg,payload_kg,kp,kd,criterion,stable\n1,2,3,4,5,1\n"),
                    "missing column 'kvc'");
  CHECK_THROWS_WITH(parse(kHeader + "10,0.3,400,200,0,1e-4,1,5\n"), "has 8 fields");
  CHECK_THROWS_WITH(parse(kHeader + "10,0.3,abc,200,0,1e-4,1\n"), "column 'kp': 'abc'");
  CHECK_THROWS_WITH(parse(kHeader + "10,0.3,400,nan,0,1e-4,1\n"), "column 'kd': 'nan'");
  CHECK_THROWS_WITH(parse(kHeader + "10,0.3,400,200,0,nan,1\n"), "column 'criterion'");
  CHECK_THROWS_WITH(parse(kHeader + "10,0.3,400,200,0,1e-4,2\n"), "not 0 or 1");
  CHECK_THROWS_WITH(parse(kHeader + "10,0.3,400,200,0,inf,1\n"), "stable row needs a finite");
  CHECK_THROWS_WITH(parse(kHeader + "10,0.3,400,200,0,1e-3,0\n"), "unstable row has criterion inf");
  CHECK_THROWS_WITH(parse("payload_kg,theta_ref_deg,kp,kd,kvc,criterion,stable\n1,2,3,4,5,1,1\n"),
                    "must be column 1");

  // With a sidecar: its domain applies, and rows outside it are refused.
  {
    nlohmann::json meta = {{"format_version", kDatasetFormatVersion},
                           {"input_names", Domain::arm_default().names()},
                           {"domain", Domain::arm_default().to_json()},
                           {"n", 3}};
    const Dataset d = parse_dataset(kHeader + "10,0.3,400,200,0,1e-4,1\n", meta, "m.csv");
    CHECK(d.domain == Domain::arm_default());
    CHECK(d.missing_rows() == 2);
    CHECK_THROWS_WITH(parse_dataset(kHeader + "30,0.3,400,200,0,1e-4,1\n", meta, "m.csv"),
                      "theta_ref_deg = 30 is outside the domain [5, 25]");
    meta["format_version"] = 3;
    CHECK_THROWS_WITH(parse_dataset(kHeader + "10,0.3,400,200,0,1e-4,1\n", meta, "m.csv"),
                      "format_version must be 1 or 2, got 3");
  }

  // Domain overrides from JSON.
  {
    Domain d = Domain::arm_default();
    d.apply_json(nlohmann::json::parse(R"({"kvc": [0, 5e5]})"), "domain.json");
    CHECK(d.variables[4].upper == 5e5);
    CHECK_THROWS_WITH(d.apply_json(nlohmann::json::parse(R"({"kvx": [0, 1]})"), "domain.json"),
                      "unknown domain variable 'kvx'");
    CHECK_THROWS_WITH(d.apply_json(nlohmann::json::parse(R"({"kp": [9, 1]})"), "domain.json"),
                      "'kp' has range [9, 1]");
    CHECK_THROWS_WITH(d.apply_json(nlohmann::json::parse(R"({"kp": 3})"), "domain.json"),
                      "'kp' must be a range");
    std::string why;
    const double x[5] = {10, 0.3, 400, 200, 6e5};
    CHECK(!d.contains(x, &why));
    CHECK(why.find("kvc = 600000") != std::string::npos);
  }
  return flextune_test::report();
}
