// Files are written atomically: content goes to a temporary file in the same folder,
// which is flushed and renamed over the target. An interrupted run leaves either the
// old file or the new one, never a truncated one.
#pragma once

#include <filesystem>
#include <string_view>

namespace flextune::io {

/// Writes `content` to `path` atomically. Throws std::runtime_error naming the path.
void write_file_atomically(const std::filesystem::path& path, std::string_view content);

/// Reads a whole file. Throws std::invalid_argument naming the path if there is no such
/// file, std::runtime_error if it cannot be read.
std::string read_file(const std::filesystem::path& path);

}  // namespace flextune::io
