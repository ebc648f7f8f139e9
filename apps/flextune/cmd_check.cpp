// flextune check: the adaptive PID's Assumptions 1–4 (DESIGN §7) for a known plant.
// Exits 0 when all four hold and 3 when one fails ("the property does not hold", as an
// unstable loop is 3): a script can test the plant without parsing the report.
#include "cli_common.hpp"
#include "commands.hpp"

#include <flextune/adaptive/assumptions.hpp>
#include <flextune/adaptive/files.hpp>

#include <cstdio>
#include <memory>

namespace flextune::cli {
namespace {

struct CheckCliOptions {
  std::string plant_path, reference_path;
  bool json = false;
};

int run_check(const CheckCliOptions& o) {
  const adaptive::LinearPlant plant = adaptive::read_plant_file(o.plant_path);
  const adaptive::ReferenceModel reference = adaptive::read_reference_file(o.reference_path);
  try {
    reference.validate(plant.outputs());
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(o.reference_path + ": " + e.what());
  }
  const adaptive::AssumptionReport report = adaptive::check_assumptions(plant, reference);
  if (o.json) {
    print_json(report.to_json());
  } else {
    std::printf("%s", report.FullReport().c_str());
  }
  if (!report.all_hold()) {
    std::fprintf(stderr, "flextune: an assumption fails: %s\n", report.BriefReport().c_str());
    return 3;
  }
  return 0;
}

}  // namespace

void add_check_command(CLI::App& app) {
  auto options = std::make_shared<CheckCliOptions>();
  CLI::App* cmd = app.add_subcommand(
      "check", "report the adaptive PID's assumptions 1-4 for a known plant and reference");
  cmd->add_option("--plant", options->plant_path,
                  "JSON file with the plant {A, B, C, d_i, d_o, x0}")
      ->required();
  cmd->add_option("--reference", options->reference_path,
                  "JSON file with the reference model {A_M, B_M, C_M, u_M, x_M0}")
      ->required();
  cmd->add_flag("--json", options->json, "print one JSON object on stdout");
  cmd->callback([options] {
    const int code = run_check(*options);
    if (code != 0) throw CLI::RuntimeError(code);
  });
}

}  // namespace flextune::cli
