// Merging the parts of a sharded run (data/shard.hpp) into the file the unsharded run
// writes: the same rows in design-index order, the same sidecar (without "shard").
#pragma once

#include <flextune/data/dataset.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace flextune::data {

struct MergeOptions {
  /// The parts' CSV files (each with its sidecar), in any order; at least one.
  std::vector<std::filesystem::path> parts;
  /// The whole data set. Refused when it is one of the parts; when it exists, it must
  /// have the recipe of the parts (a rerun of the same merge), else it is not overwritten.
  std::filesystem::path out;

  /// Throws std::invalid_argument naming the field: no parts, an empty out.
  void validate() const;
};

struct MergeSummary {
  std::size_t parts = 0;     ///< files merged (= the shard count)
  std::size_t rows = 0;      ///< rows written (= n)
  std::size_t unstable = 0;  ///< among them
};

/// Loads the parts and checks, before anything is written, that each is a part ("shard"
/// in its sidecar), complete (every index of its range, none outside), that all share one
/// recipe (the sidecar without "shard") and one count n, and that together they are parts
/// 1 … n, each once. A refusal is std::invalid_argument naming the file, its shard and the
/// rule broken. Returns the whole data set (provenance without "shard").
Dataset merge_shards(const std::vector<std::filesystem::path>& parts);

/// merge_shards(options.parts), then saved to options.out atomically (sidecar first).
/// Output paths are checked before the parts are read.
MergeSummary merge(const MergeOptions& options);

}  // namespace flextune::data
