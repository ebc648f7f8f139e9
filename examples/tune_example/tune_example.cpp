// Calling flextune::tune() from C++: the Kvc for a 20° move with a 0.4 kg payload,
// first on the oracle alone, then with the default surrogate (built and cached on
// first use). Exits non-zero if no stable gain is found.
#include <flextune/tune/default_surrogate.hpp>
#include <flextune/tune/tune.hpp>

#include <cstdio>

int main() {
  flextune::tune::TuneRequest request;
  request.task.theta_ref_rad = 20.0 * 3.14159265358979323846 / 180.0;
  request.task.payload_mass_kg = 0.4;
  request.task.gains = {600.0, 400.0, 0.0};  // Kp, Kd fixed; Kvc tuned
  request.strategy = flextune::tune::parse_strategy("oracle");
  const flextune::tune::TuneSummary direct = flextune::tune::tune(request);
  std::printf("oracle only:\n%s\n", direct.brief_report().c_str());

  const flextune::tune::DefaultSurrogate surrogate = flextune::tune::default_surrogate({});
  request.model = &surrogate.model;
  request.strategy = flextune::tune::parse_strategy("surrogate-then-oracle");
  const flextune::tune::TuneSummary fast = flextune::tune::tune(request);
  std::printf("surrogate, refined on the oracle:\n%s", fast.brief_report().c_str());
  return direct.feasible && fast.feasible ? 0 : 1;
}
