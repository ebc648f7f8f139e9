// Name tables of closed enums, one entry per value ({value, name, …}), looked up both ways:
// one idiom for every enum the reports and files spell out (optimizers, terminations,
// strategies, stages, fallbacks, samplings).
#pragma once

#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace flextune::util {

/// An entry of a table that needs only a name and a sentence.
template <class E>
struct Named {
  E value;
  std::string_view name, description;
};

/// The entry of `value`; a value outside the table is a programming error (logic_error).
template <class Entry, std::size_t N, class E>
const Entry& entry_of(const Entry (&table)[N], E value) {
  for (const Entry& entry : table) {
    if (entry.value == value) return entry;
  }
  throw std::logic_error("a value outside its enum");
}

/// The entry named `name`, or nullptr.
template <class Entry, std::size_t N>
const Entry* entry_named(const Entry (&table)[N], std::string_view name) {
  for (const Entry& entry : table) {
    if (entry.name == name) return &entry;
  }
  return nullptr;
}

/// Every name, in table order.
template <class Entry, std::size_t N>
std::vector<std::string> names_of(const Entry (&table)[N]) {
  std::vector<std::string> names;
  for (const Entry& entry : table) names.emplace_back(entry.name);
  return names;
}

}  // namespace flextune::util
