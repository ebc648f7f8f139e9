// What determines one oracle run, as an exact key (DESIGN §11: "keyed by everything that
// determines it"): the plant (every parameter, the payload and the number of modes among
// them), the control law and all three gains, and every simulation option (task θref,
// horizon, divergence bounds, actuator limit, which metrics are observed and on which
// grid, settling band, initial state, integrator and its settings). Doubles are kept by
// their bit pattern, so a key differing in the last bit of one gain is another key.
//
// The simulator's own code is part of what determines a run but is not in these
// inputs: kOracleRevision stands for it, and must be raised whenever a change to
// plant/, control/ or sim/ changes any run's result, so that records of the old oracle
// are never used for the new one (they stay in the file, unused, until the cap drops
// them or `flextune archive clear`).
#pragma once

#include <flextune/control/law.hpp>
#include <flextune/plant/arm.hpp>
#include <flextune/sim/simulator.hpp>

#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace flextune::archive {

/// Raise when the oracle's results change (see above). Part of every key.
/// 2: the time-domain metrics from each step's dense output (sim/grid_metrics) instead of
/// solver returns at every grid point, and the missed peak |u| at N = 5 fixed after it:
/// metric values and rhs_evaluations of metric runs changed, so revision-1 records of
/// those builds must not answer for this one.
inline constexpr std::uint32_t kOracleRevision = 2;

struct RunKey {
  plant::ArmParams arm;  ///< with the task's payload in payload_mass_kg
  std::string law;       ///< control::make_law name
  control::Gains gains;  ///< all three, tuned and fixed alike
  /// The run's options; θref is options.theta_ref_rad. A run that records a trajectory
  /// (sample_interval_s > 0) is not archived: archivable() says so.
  sim::SimulationOptions options;
  std::uint32_t oracle_revision = kOracleRevision;

  /// Whether a run with these options can be archived: it stores no trajectory.
  bool archivable() const { return options.sample_interval_s == 0; }
  /// The exact encoding; two keys are the same run exactly when their bytes are equal.
  /// Throws std::invalid_argument for a key that is not archivable().
  std::string bytes() const;
  /// Decodes bytes(); throws std::runtime_error for bytes that are not a key.
  static RunKey from_bytes(std::string_view bytes);
};

/// The key's fields as (name, value) pairs for a CSV row, values with 17 significant
/// digits (they read back to the same double), in a fixed order.
std::vector<std::pair<std::string, std::string>> key_columns(const RunKey& key);
/// The plant without its payload, for grouping records: "L 0.7, EI 6.3, ..., N 2", each
/// value the shortest text that reads back to it exactly.
std::string plant_text(const plant::ArmParams& arm);

}  // namespace flextune::archive
