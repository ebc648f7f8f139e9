// Presentation of simulation results shared by the CLI and library users: JSON records,
// trajectory CSV, and the chapter's Figs. 17–19 (joint angle, tip position and tip
// deflection against time, several runs overlaid).
#pragma once

#include <flextune/plant/arm.hpp>
#include <flextune/sim/simulator.hpp>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace flextune::sim {

/// One labelled run for reports and plots.
struct LabelledRun {
  std::string label;  ///< e.g. "Kvc = 2e5"
  double kvc_V_s_per_m2 = 0;
  SimulationResult result;
};

/// The criteria (DESIGN §8's metric names), stability, `settled` and cost of a run as JSON
/// (∞ and NaN become null: a settling time of null means not settled).
nlohmann::json criteria_json(const SimulationResult& result);

/// Trajectories of several runs as CSV text (a `kvc` column first), SI units except
/// theta in degrees as named.
std::string trajectories_csv(const std::vector<LabelledRun>& runs);

/// Renders the three-panel response plot (PNG or SVG by extension).
void plot_responses(const std::vector<LabelledRun>& runs, double theta_ref_rad,
                    const std::filesystem::path& output, const std::string& title);

}  // namespace flextune::sim
