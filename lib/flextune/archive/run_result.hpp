// What the archive keeps of a run: the whole sim::SimulationResult but its trajectory
// (archived runs record none), every double by its bit pattern, so that a result read
// back gives the evaluation the run gave, bit for bit.
#pragma once

#include <flextune/sim/simulator.hpp>

#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace flextune::archive {

std::string result_bytes(const sim::SimulationResult& result);
/// Throws std::runtime_error for bytes that are not a result.
sim::SimulationResult result_from_bytes(std::string_view bytes);
/// The result's fields as (name, value) pairs for a CSV row (17 significant digits;
/// inf and nan as such), in a fixed order.
std::vector<std::pair<std::string, std::string>> result_columns(const sim::SimulationResult& r);

}  // namespace flextune::archive
