// JSON files with messages that name the file and what is wrong.
#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

namespace flextune::io {

/// Reads and parses a JSON file; throws std::invalid_argument "<path>: malformed JSON: …"
/// or std::runtime_error when the file cannot be read.
nlohmann::json read_json_file(const std::filesystem::path& path);

/// Writes `value` pretty-printed, atomically.
void write_json_file(const std::filesystem::path& path, const nlohmann::json& value);

/// A required finite number at `key` of object `j`; throws std::invalid_argument naming
/// `what` (e.g. the file) and the key when it is missing, not a number, or not finite.
double require_number(const nlohmann::json& j, const std::string& key, const std::string& what);

/// v's value when it is an integer that fits int64: a JSON integer, or a number with an
/// exponent or a zero fraction (1e3, 1000.0, as writers and hands produce them); nullopt
/// for anything else (a fraction, a string, beyond int64).
std::optional<std::int64_t> json_integer(const nlohmann::json& v);

/// v as a JSON number, or null when it is not finite (∞ and NaN have no JSON form; the
/// reports write an unstable run's criterion, a metric not reached, no limit as null).
nlohmann::json json_number(double v);

}  // namespace flextune::io
