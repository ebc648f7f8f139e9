#include <flextune/sim/fast_oracle.hpp>
#include <flextune/sim/fast_runner.hpp>
#include <flextune/sim/simulator.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace flextune::sim::fast {

std::optional<control::Gains> supported_gains(const control::ControlLaw& law) {
  if (const auto* mpid = dynamic_cast<const control::MpidLaw*>(&law)) return mpid->gains();
  if (const auto* pd = dynamic_cast<const control::PdLaw*>(&law)) return pd->gains();
  return std::nullopt;
}

namespace {

using detail::Runner;

template <int dof>
Outcome run_dof(const plant::ArmModel& model, const control::Gains& gains,
                const SimulationOptions& options, const std::vector<double>& initial,
                const Observation* obs) {
  if (options.secondary_criteria) {
    return Runner<dof, 5>(model, gains, options).run(initial, options, obs);
  }
  return Runner<dof, 1>(model, gains, options).run(initial, options, obs);
}

}  // namespace

Outcome run(const plant::ArmModel& model, const control::Gains& gains,
            const SimulationOptions& options, const std::vector<double>& initial_state,
            const Observation* observation) {
  switch (model.dof()) {
    case 2:
      return run_dof<2>(model, gains, options, initial_state, observation);
    case 3:
      return run_dof<3>(model, gains, options, initial_state, observation);
    case 4:
      return run_dof<4>(model, gains, options, initial_state, observation);
    case 5:
      return run_dof<5>(model, gains, options, initial_state, observation);
    case 6:
      return run_dof<6>(model, gains, options, initial_state, observation);
    default:
      throw std::invalid_argument("fast oracle: " + std::to_string(model.modes()) +
                                  " modes, the fast path takes 1..5");
  }
}

}  // namespace flextune::sim::fast
