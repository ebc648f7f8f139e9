// Gain schedules (DESIGN §10): the gains of a study tuned and verified on the oracle at
// every point of a rectangular grid over the task variables (θref, Mt), saved as JSON and
// CSV, and interpolated between grid points.
//
// Building. Every grid point is the study's TuneRequest with its task moved there, tuned by
// tune() (in parallel threads; tune() is thread-safe) with the study's strategy. For the
// surrogate-then-oracle strategy the refinement on the oracle runs at every point
// (Refinement::every_point, the default) or only where the `surrogate` strategy's verified
// objective disagrees with its prediction (Refinement::where_disagree); the default was
// chosen by measurement (benchmarks/schedule --seed 5 and --seed 6, docs/measurements.md):
// on the 5 x 6 grid θref 5:25:5 x Mt 0.25:0.5:0.05 at Kp 600, Kd 400, every_point spends 8
// oracle runs a point for a regret at the grid points of 0.002 % mean, 0.045 % worst;
// where_disagree (tolerance 5 %) 2.8 runs for 0.06 % mean, 0.49 % worst, and the Kvc it
// interpolates off the grid has a mean regret of 0.19 % where every_point's has 0.12 %
// (100 held-out tasks). Not equal regret, and the saving (25 ms of a 60 ms build) is small
// beside the 5 s goal: every_point is the default.
//
// Interpolation. Bilinear in (θref, Mt) over the grid cell that holds the task, each gain
// on its own, Kvc linearly (KvcInterpolation::linear, the default) or in the coordinate
// log(Kvc + 2e4) (KvcInterpolation::log_offset, DESIGN §10's alternative). Measured on 100
// held-out off-grid tasks (benchmarks/schedule --seed 5 and --seed 6, never the tasks the
// figures are reported on), the regret of the interpolated Kvc against each task's dense
// oracle optimum: linear 0.149 % and 0.098 % mean, 0.86 % and 0.97 % worst; log 0.155 % and
// 0.083 % mean, 0.96 % and 1.12 % worst. The logarithm does not measure better (its mean
// wins on one seed, loses on the other, its worst is higher on both), so the plain bilinear
// table is the default. At a grid point the stored gains are returned exactly. A task outside the
// grid is refused, naming the variable, its value and the grid's range; a grid point whose tuning
// is not feasible stays in the schedule, marked, and an interpolation that would give it a non-zero
// weight is refused, naming it.
#pragma once

#include <flextune/tune/default_surrogate.hpp>
#include <flextune/tune/study.hpp>
#include <flextune/tune/tune.hpp>

#include <nlohmann/json.hpp>

#include <cstddef>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace flextune::tune {

/// The schedule file's format (Schedule::to_json): "flextune-schedule", version 1.
inline constexpr const char* kScheduleFormat = "flextune-schedule";
inline constexpr int kScheduleFormatVersion = 1;
/// Grid points per schedule: each is one tuning (milliseconds on the surrogate, up to a
/// second on the oracle), so 2 500 is minutes of work and finer than any use of a table.
inline constexpr std::size_t kMaxSchedulePoints = 2500;

/// One axis of the grid: start, start + step, …, stop (stop included; (stop − start)/step a
/// whole number to within 1e-9 of the count, the last point exactly stop).
struct GridAxis {
  std::string name;  ///< "theta_ref_deg" (deg) or "payload_kg" (kg)
  double start = 0, stop = 0, step = 1;

  /// Throws std::invalid_argument "<what> = <text>: <rule>" naming the axis: finite start,
  /// stop and step; step > 0; stop >= start; a whole number of steps; at most
  /// kMaxSchedulePoints points.
  void validate(const std::string& what) const;
  std::size_t size() const;
  std::vector<double> points() const;
  /// "5:25:5" (shortest round-trip numbers).
  std::string text() const;
  /// Reads "start:stop:step" (stop included); throws std::invalid_argument naming `what`.
  static GridAxis parse(const std::string& name, const std::string& text, const std::string& what);
};

/// The grid of a schedule: θref (deg) × Mt (kg), θref-major (point (i, j) is index
/// i · payload_kg.size() + j).
struct ScheduleGrid {
  GridAxis theta_ref_deg{"theta_ref_deg", 0, 0, 1};
  GridAxis payload_kg{"payload_kg", 0, 0, 1};

  std::size_t size() const { return theta_ref_deg.size() * payload_kg.size(); }
  /// Each axis (GridAxis::validate), the point count (≤ kMaxSchedulePoints), and every
  /// point a task tune() accepts: |θref| in [kMinAbsThetaRef_deg, kMaxAbsThetaRef_deg],
  /// Mt >= 0. Messages name `what` (e.g. "--grid", "schedule").
  void validate(const std::string& what) const;
  /// {"theta_ref_deg": "5:25:5", "payload_kg": "0.25:0.5:0.05"} — the study key's form.
  nlohmann::json to_json() const;
};

/// The study key "schedule": an object with both axes as "start:stop:step" strings; any
/// other key or form is refused naming `path` (e.g. "schedule.payload_kg"), value and rule.
ScheduleGrid parse_schedule_grid(const nlohmann::json& j, const std::string& path);
/// The command line's form: items "theta_ref_deg=5:25:5" and "payload_kg=0.25:0.5:0.05",
/// each axis once, both given. Messages name `what` (the option, "--grid").
ScheduleGrid parse_grid_items(const std::vector<std::string>& items, const std::string& what);

/// How Kvc is interpolated between grid points (see the top of this file).
enum class KvcInterpolation { linear, log_offset };
/// The offset of KvcInterpolation::log_offset: log(Kvc + 2e4) V s/m², the surrogate's own.
inline constexpr double kScheduleKvcLogOffset = 2e4;
/// "linear", "log(kvc + 20000)".
std::string_view kvc_interpolation_name(KvcInterpolation mode);

/// Where the surrogate-then-oracle strategy refines on the oracle (see the top of this file).
enum class Refinement { every_point, where_disagree };
/// "every-point", "where-disagree".
std::string_view refinement_name(Refinement refinement);

struct ScheduleOptions {
  /// Threads tuning grid points at once; 0: tune::oracle_threads() (the hardware's, or an
  /// installed run farm's capacity), and never more than there are points. ≤ 256.
  unsigned threads = 0;
  /// Only for a study whose strategy is surrogate-then-oracle (others run as they are).
  Refinement refinement = Refinement::every_point;
  /// where_disagree: a point is refined when |J_oracle − J_surrogate| / J_oracle at the
  /// `surrogate` strategy's answer exceeds this, or that answer is not feasible. In (0, 10].
  double disagreement_tolerance = 0.05;
  KvcInterpolation kvc_interpolation = KvcInterpolation::linear;
  /// Called after each point (from the worker threads, one at a time): points done, total.
  std::function<void(std::size_t done, std::size_t total)> progress;

  /// Throws std::invalid_argument naming the field and its value.
  void validate() const;
};

/// One grid point's tuning.
struct SchedulePoint {
  double theta_ref_deg = 0, payload_kg = 0;
  std::vector<double> gains;       ///< Schedule::gain_names order: kp, kd, kvc (fixed ones too)
  double objective_oracle = 0;     ///< +∞ when the run diverged
  double objective_surrogate = 0;  ///< NaN without a model
  bool feasible = false, stable = false, settled = false;
  std::vector<RequirementCheck> requirements;  ///< the study's order, with margins
  long oracle_evaluations = 0, surrogate_evaluations = 0;
  double wall_time_s = 0;  ///< of this point's tuning (while other threads ran beside it)
  std::string strategy;    ///< the strategy that produced the gains
  bool refined = false;    ///< where_disagree: the surrogate's answer was refined
  std::string fallback = "none";
  std::vector<std::string> notes;
};

/// The interpolated gains at a task, and the grid points that gave them.
struct ScheduleEvaluation {
  double theta_ref_deg = 0, payload_kg = 0;
  std::vector<std::string> gain_names;
  std::vector<double> gains;
  struct Corner {
    std::size_t index = 0;  ///< into Schedule::points
    double theta_ref_deg = 0, payload_kg = 0;
    double weight = 0;  ///< > 0; the weights sum to 1
  };
  std::vector<Corner> corners;
  double gain(const std::string& name) const;
  /// theta_ref_deg, payload_kg, gains (name → value), corners (each index, theta_ref_deg,
  /// payload_kg, weight).
  nlohmann::json to_json() const;
};

struct Schedule {
  ScheduleGrid grid;
  std::vector<std::string> gain_names = {"kp", "kd", "kvc"};
  std::vector<std::string> tuned_gains;  ///< the study's tuned gains (the others are fixed)
  KvcInterpolation kvc_interpolation = KvcInterpolation::linear;
  std::vector<SchedulePoint> points;  ///< grid.size(), θref-major
  nlohmann::json study;               ///< the study the schedule was built from, as read
  std::string study_source;           ///< its path
  std::string strategy;               ///< the study's strategy
  std::string refinement;             ///< refinement_name() of the build
  double wall_time_s = 0;             ///< of the whole build (the surrogate's build excluded)
  long oracle_evaluations = 0, surrogate_evaluations = 0;
  unsigned threads = 0;

  const SchedulePoint& at(std::size_t i_theta, std::size_t j_payload) const;
  std::size_t feasible_count() const;

  /// The gains at (θref, Mt): bilinear between the grid points around it (top of this
  /// file). Throws std::invalid_argument when the task is outside the grid (naming the
  /// variable, value and range) or non-finite, and ScheduleInfeasible when a grid point of
  /// non-zero weight was not feasible.
  ScheduleEvaluation evaluate(double theta_ref_deg, double payload_kg) const;

  /// The structure: grid valid, one point per grid node at its task, gains finite and
  /// sized, the gain names kp, kd, kvc, tuned gains among them, and Kvc > −2e4 for
  /// log_offset. Throws std::invalid_argument naming the field, value and rule.
  void validate(const std::string& source) const;

  /// format, format_version, flextune_version, grid (each axis: start, stop, step, points),
  /// gain_names, tuned_gains, interpolation, study, study_source, strategy, refinement,
  /// threads, wall_time_s, oracle_evaluations, surrogate_evaluations, feasible_points and
  /// points (per point: theta_ref_deg, payload_kg, gains by name, objective_oracle,
  /// objective_surrogate, feasible, stable, settled, requirements by metric {bound, oracle,
  /// surrogate, margin, holds}, oracle_evaluations, surrogate_evaluations, wall_time_s,
  /// strategy, refined, fallback, notes). ∞ and NaN as null.
  nlohmann::json to_json() const;
  /// Reads to_json()'s form; every key checked (a missing or unknown key, a wrong type, a
  /// value outside its rule, a point not at its grid node is std::invalid_argument
  /// "<source>: <key path> …" naming key, value and rule), then validate().
  static Schedule from_json(const nlohmann::json& j, const std::string& source);
  static Schedule load(const std::filesystem::path& path);
  /// Atomic JSON (io::write_json_file).
  void save(const std::filesystem::path& path) const;
  /// One row per point: theta_ref_deg, payload_kg, each gain, objective_oracle,
  /// objective_surrogate, feasible, stable, settled, a <metric>_margin column per
  /// requirement, oracle_evaluations, surrogate_evaluations, wall_time_s, refined.
  std::string csv() const;
  void save_csv(const std::filesystem::path& path) const;
  /// A few lines: the grid, feasible points, the cost, and each point not feasible.
  std::string brief_report() const;
};

/// Thrown by Schedule::evaluate when the interpolation would use an infeasible grid point.
class ScheduleInfeasible : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Tunes the study at every grid point (top of this file). The study's request must carry
/// a model for the surrogate strategies (tune() checks it was made for the study's oracle);
/// every grid point is checked before any work: inside the model's θref and Mt domain, and
/// a task the study's plant accepts (std::invalid_argument naming the point). A study with
/// an uncertainty set (robust tuning) is refused: each point tunes the nominal plant.
Schedule build_schedule(const Study& study, const ScheduleGrid& grid,
                        const ScheduleOptions& options = {});

/// default_surrogate_options(request) for a schedule: its domain holds every grid point
/// (θref and Mt widened to the grid's corners) beside the request's gains, so a grid inside
/// the default domain shares the default model. Same refusals.
DefaultSurrogateOptions default_surrogate_options(const TuneRequest& request,
                                                  const ScheduleGrid& grid);

/// The heat maps over the grid (gnuplot; PNG or SVG by extension): the tuned Kvc and the
/// oracle's objective, each cell labelled with its value, infeasible points crossed out.
void plot_schedule(const Schedule& schedule, const std::filesystem::path& output);

}  // namespace flextune::tune
