// Files are written atomically: content goes to a temporary file in the same folder,
// which is flushed and renamed over the target. An interrupted run leaves either the
// old file or the new one, never a truncated one.
//
// The rename replaces what the path names, so it is used only where that is a regular
// file (or nothing yet): a symlink is followed and its target replaced (the link stays a
// link); a FIFO or a device (/dev/null, /dev/stdout) is written in place, never renamed
// over or removed; a folder or a socket is refused.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace flextune::io {

/// Writes `content` to `path` as described above. Throws std::invalid_argument for an
/// empty path, std::runtime_error naming the path and the reason for everything the file
/// system refuses (missing folder, a folder or socket at `path`, a full disk, ...); on a
/// failure a regular file at `path` keeps its old content and no temporary file remains.
void write_file_atomically(const std::filesystem::path& path, std::string_view content);

/// The file a write to `path` reaches: symlinks at the end of the path followed (each
/// relative target taken from the link's folder), to a file that may not exist yet.
/// Throws std::runtime_error naming `path` for a loop of links.
std::filesystem::path write_target(const std::filesystem::path& path);

/// Checks, before any work, that write_file_atomically(path, ...) will not be refused:
/// std::invalid_argument "<what>: empty file name" for an empty path; std::runtime_error
/// "<what>: cannot write <path>: <reason>" when, through symlinks, it is a folder or a
/// socket, an existing file is not writable, or (for a regular or new file) its folder
/// does not exist, is not a folder or is not writable. `what` names the path for the user,
/// e.g. the option "--out".
void check_writable(const std::filesystem::path& path, const std::string& what);

/// A path option of a command, for check_outputs.
struct PathOption {
  std::string option;  ///< e.g. "--out"
  std::filesystem::path path;
};

/// True when `a` and `b` name one file: both exist and are the same file (also through
/// symlinks or hard links), or neither exists and they resolve to the same path.
bool same_file(const std::filesystem::path& a, const std::filesystem::path& b);

/// Everything about a command's outputs that can be known before its work: no output is
/// the same file as an input or as another output (std::invalid_argument naming both
/// options and the path), and each output passes check_writable. Empty paths (options not
/// given) are skipped.
void check_outputs(const std::vector<PathOption>& outputs, const std::vector<PathOption>& inputs);

/// Reads a whole file. Throws std::invalid_argument naming the path if there is no such
/// file, std::runtime_error if it cannot be read.
std::string read_file(const std::filesystem::path& path);

}  // namespace flextune::io
