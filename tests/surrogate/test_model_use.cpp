// surrogate::model_mismatch / check_model_use: a model is compared with the setting it is
// used in, field by field in a fixed order, and the first difference is named with both
// values; a missing record is a difference; the payload (a model input) is not compared.
// The fixture is tests/surrogate/data/model.json (default arm, law mpid, 10 s, default
// integrator: its record says dop853 since issue 13, though its numbers were fitted to
// ARKODE's, which agree to 1e-7), with its record edited here where a case needs it.
#include <flextune/io/json_file.hpp>
#include <flextune/surrogate/model_use.hpp>

#include "check.hpp"

#include <functional>
#include <stdexcept>

using namespace flextune;
using namespace flextune::surrogate;

int main() {
  const nlohmann::json fixture =
      io::read_json_file(std::string(FLEXTUNE_SOURCE_DIR) + "/tests/surrogate/data/model.json");
  const Model model = Model::from_json(fixture, "model.json");
  const auto edited = [&](const std::function<void(nlohmann::json&)>& edit) {
    nlohmann::json j = fixture;
    edit(j["provenance"]["data_provenance"]);
    return Model::from_json(j, "edited.json");
  };

  // A model recorded for the ARKODE oracle (the default before issue 13) is not taken for
  // the dop853 one: the same criterion to 1e-6, but another computation.
  {
    const Model old = edited([](nlohmann::json& d) {
      d["integrator"]["method"] = "arkode-erk";
      d["integrator"]["relative_tolerance"] = 1e-8;
      d["integrator"]["absolute_tolerance"] = 1e-10;
    });
    CHECK(model_mismatch(old, ModelUse{}) ==
          "edited.json was trained for integrator method = 'arkode-erk', this run uses "
          "method = 'dop853'");
  }

  // The setting it was made for, whatever the payload.
  ModelUse use;
  CHECK(model_mismatch(model, use) == "");
  use.arm.payload_mass_kg = 0.3;
  CHECK(model_mismatch(model, use) == "");
  CHECK(check_model_use(model, use, false) == "");

  // Each kind of difference, named with both values.
  {
    ModelUse u;
    u.integrator.relative_tolerance = 1e-6;
    CHECK(model_mismatch(model, u) ==
          "model.json was trained for integrator relative_tolerance = 1e-05, this run uses "
          "relative_tolerance = 1e-06");
  }
  {
    ModelUse u;
    u.integrator.method = ode::Method::cvode_bdf;
    CHECK(model_mismatch(model, u) ==
          "model.json was trained for integrator method = 'dop853', this run uses "
          "method = 'cvode-bdf'");
  }
  {
    ModelUse u;
    u.integrator.erk_table = "ARKODE_VERNER_8_5_6";
    CHECK_THROWS_WITH(check_model_use(model, u, false), "integrator erk_table");
  }
  {
    ModelUse u;
    u.t_final_s = 20;
    CHECK(model_mismatch(model, u) ==
          "model.json was trained for horizon t_final_s = 10 s, this run uses 20 s");
  }
  {
    ModelUse u;
    u.arm.payload_inertia_kg_m2 = 1e-3;
    CHECK(model_mismatch(model, u) ==
          "model.json was trained for plant Jt = 0, this run uses Jt = 0.001");
  }
  // The first difference, in the documented order: the plant before the law.
  {
    ModelUse u;
    u.law = "pd";
    u.arm.flexural_rigidity_N_m2 = 12.6;
    CHECK(model_mismatch(model, u) ==
          "model.json was trained for plant EI = 6.3, this run uses EI = 12.6");
    u.arm.flexural_rigidity_N_m2 = 6.3;
    CHECK(model_mismatch(model, u) == "model.json was trained for law 'mpid', this run uses 'pd'");
  }
  // A record of another criterion, and missing records.
  {
    const Model other = edited([](nlohmann::json& p) { p["criterion"] = "integral of e^2 dt"; });
    CHECK_THROWS_WITH(check_model_use(other, use, false),
                      "edited.json was trained for criterion 'integral of e^2 dt'");
    const Model old = edited([](nlohmann::json& p) { p.erase("integrator"); });
    CHECK_THROWS_WITH(check_model_use(old, use, false),
                      "edited.json has no record of the integrator settings it was trained for");
    const Model bare = edited([](nlohmann::json& p) { p = nlohmann::json::object(); });
    CHECK_THROWS_WITH(check_model_use(bare, use, false),
                      "edited.json has no record of the plant it was trained for");
  }
  // The actuator limit, compared last. The fixture's data set is of format 1, which had no
  // limit: it counts as made without one.
  {
    ModelUse u;
    u.max_abs_command_V = 300;
    CHECK(model_mismatch(model, u) ==
          "model.json was trained for actuator limit u_max_V = none, this run uses 300 V");
    const auto limited_to = [&](const nlohmann::json& limit) {
      return edited([&](nlohmann::json& p) {
        p["format_version"] = 2;
        p["metrics"] = nlohmann::json::array();
        p["u_max_V"] = limit;
      });
    };
    const Model limited = limited_to(300.0);
    CHECK(model_mismatch(limited, u) == "");
    CHECK(model_mismatch(limited, use) ==
          "edited.json was trained for actuator limit u_max_V = 300 V, this run uses none");
    u.max_abs_command_V = 250;
    CHECK(model_mismatch(limited, u) ==
          "edited.json was trained for actuator limit u_max_V = 300 V, this run uses 250 V");
    CHECK(model_mismatch(limited_to(nullptr), use) == "");
    // A format-2 record without the field is a missing record.
    const Model unrecorded = edited([](nlohmann::json& p) { p["format_version"] = 2; });
    CHECK_THROWS_WITH(check_model_use(unrecorded, use, false),
                      "edited.json has no record of the actuator limit it was trained for");
    // Another field differing too: the earlier one in the order is named.
    u.t_final_s = 20;
    CHECK(model_mismatch(limited, u) ==
          "edited.json was trained for horizon t_final_s = 10 s, this run uses 20 s");
  }

  // Refused with the way round it; allowed, the same sentence comes back as a warning.
  {
    ModelUse u;
    u.law = "pd";
    CHECK_THROWS(check_model_use(model, u, false), std::invalid_argument);
    CHECK_THROWS_WITH(check_model_use(model, u, false),
                      "this run uses 'pd' (use --allow-model-mismatch to use it anyway)");
    CHECK(check_model_use(model, u, true) ==
          "model.json was trained for law 'mpid', this run uses 'pd'; used anyway "
          "(--allow-model-mismatch)");
  }
  return flextune_test::report();
}
