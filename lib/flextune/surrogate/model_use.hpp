// Whether a model was made for what it is used with. A network trained on data from one
// plant, law, horizon, integrator or actuator limit predicts another setting's criterion
// wrongly (by 3× to 160× on the arm) without any sign of it, so every use compares the
// setting recorded in the model's data provenance with its own and refuses on the first
// difference.
#pragma once

#include <flextune/plant/arm.hpp>
#include <flextune/sim/simulator.hpp>
#include <flextune/surrogate/model.hpp>

#include <limits>
#include <string>

namespace flextune::surrogate {

/// The oracle setting a model is used with. The defaults are those of the oracle that
/// tune(), sweep and compare run (tune::OracleObjective with default options).
struct ModelUse {
  plant::ArmParams arm;  ///< payload_mass_kg is not compared: it is a model input
  std::string law = "mpid";
  double t_final_s = sim::SimulationOptions{}.t_final_s;
  sim::IntegratorSettings integrator = sim::SimulationOptions{}.integrator;
  /// Actuator saturation |u| ≤ u_max of the oracle (V); infinity: none.
  double max_abs_command_V = std::numeric_limits<double>::infinity();
};

/// The first difference between what `model` was trained for (its data provenance:
/// plant symbols L, EI, rho, Jh, bv, ku, Jt, zeta, N, then law, t_final_s, criterion,
/// integrator settings and the actuator limit u_max_V, in this order) and `use`, as a
/// sentence naming the field and both values, e.g. "model.json was trained for law 'pd',
/// this run uses 'mpid'" or "model.json was trained for actuator limit u_max_V = 300 V,
/// this run uses none"; empty when there is none. A missing record (a data set without
/// provenance, an older flextune) is a difference: "model.json has no record of the
/// integrator settings it was trained for". A version-1 data set records no limit because
/// it had none (data::upgraded_provenance): its models count as made without one.
std::string model_mismatch(const Model& model, const ModelUse& use);

/// Throws std::invalid_argument with model_mismatch() and how to override it, unless
/// `allow_mismatch`; then returns "<mismatch>; used anyway (--allow-model-mismatch)" for
/// the caller to show ("" when the model fits).
std::string check_model_use(const Model& model, const ModelUse& use, bool allow_mismatch);

}  // namespace flextune::surrogate
