// Presentation of simulation results shared by the CLI and library users: JSON records,
// trajectory CSV, the chapter's Figs. 17–19 (joint angle, tip position and tip deflection
// against time, several runs overlaid), and the same with a command panel and requirement
// bounds drawn in.
#pragma once

#include <flextune/plant/arm.hpp>
#include <flextune/sim/simulator.hpp>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <limits>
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

/// Bounds drawn on a response plot (DESIGN §9); a NaN or infinite one is not drawn.
struct ResponseBounds {
  /// The settling band θref (1 ± fraction) on the joint-angle panel (0: not drawn).
  double settling_band_fraction = 0.02;
  /// A vertical line on the joint-angle panel: the joint must be inside the band after it.
  double settling_time_s = std::numeric_limits<double>::quiet_NaN();
  /// A horizontal line at θref (1 + bound/100) on the joint-angle panel.
  double overshoot_percent = std::numeric_limits<double>::quiet_NaN();
  /// ±bound on the command panel.
  double peak_abs_command_V = std::numeric_limits<double>::quiet_NaN();
  /// ±u_max, the actuator limit, on the command panel.
  double u_max_V = std::numeric_limits<double>::infinity();
};

/// Renders four panels, 1000 x 1400 pixels: joint angle θ with θref, the settling band and
/// the settling-time and overshoot bounds, over the whole move and again near θref (where
/// the band shows); tip deflection; command u with the peak-|u| bound and u_max.
void plot_responses(const std::vector<LabelledRun>& runs, double theta_ref_rad,
                    const ResponseBounds& bounds, const std::filesystem::path& output,
                    const std::string& title);

}  // namespace flextune::sim
