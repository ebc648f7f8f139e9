// Job arrays: a design cut into n deterministic parts ("shards"), each computed by its own
// job into its own file, and merged back into the file an unsharded run writes.
//
// Part i of n holds the design indices [floor((i - 1) N / n), floor(i N / n)) of a design of
// N patterns: contiguous blocks whose sizes differ by at most one, so part i is the same
// whoever computes it and the parts of one n cover every index exactly once.
#pragma once

#include <nlohmann/json.hpp>

#include <cstddef>
#include <string>

namespace flextune::data {

struct Shard {
  std::size_t index = 1;  ///< 1 ≤ index ≤ count
  std::size_t count = 1;  ///< number of parts, 1 ≤ count ≤ N (the design's size); 1: whole

  bool whole() const { return count == 1; }
  /// First design index of the part for a design of n patterns.
  std::size_t first(std::size_t n) const;
  /// One past its last design index.
  std::size_t end(std::size_t n) const;
  /// "i/n", as the option takes it.
  std::string text() const;

  /// Throws std::invalid_argument naming the part ("shard 3/2") and the rule broken:
  /// 1 ≤ index ≤ count, and count ≤ n (every part must hold at least one pattern).
  void validate(std::size_t n) const;

  /// "i/n" (decimal integers) as a Shard; anything else is refused naming `what` (the
  /// option, e.g. "--shard"), the text and the form expected. The range is checked by
  /// validate(), which knows n.
  static Shard parse(const std::string& text, const std::string& what);
};

/// The sidecar's record of a part: {"index": i, "count": n, "first_index": ...,
/// "end_index": ...} (the design indices it holds, end exclusive). A whole run records
/// none, so its sidecar is the one a run without shards writes.
nlohmann::json shard_provenance(const Shard& shard, std::size_t n);

/// The shard a sidecar records, or a whole one when it records none. Throws
/// std::invalid_argument naming `what` for a malformed record.
Shard shard_of(const nlohmann::json& provenance, const std::string& what);

}  // namespace flextune::data
