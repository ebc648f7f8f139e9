#include <flextune/io/atomic_file.hpp>
#include <flextune/io/json_file.hpp>

#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace flextune::io {

nlohmann::json read_json_file(const std::filesystem::path& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw std::invalid_argument(path.string() + " is a directory, not a JSON file");
  }
  const std::string text = read_file(path);
  // nlohmann::json keeps the last of repeated keys silently; a file that says two things
  // for one key is refused (RFC 8259: names "SHOULD be unique"), naming the key.
  std::vector<std::set<std::string>> open_objects;
  std::string duplicate;
  const auto track = [&](int, nlohmann::json::parse_event_t event, nlohmann::json& parsed) {
    using Event = nlohmann::json::parse_event_t;
    if (event == Event::object_start) {
      open_objects.emplace_back();
    } else if (event == Event::object_end) {
      if (!open_objects.empty()) open_objects.pop_back();
    } else if (event == Event::key && !open_objects.empty() && duplicate.empty()) {
      const std::string key = parsed.get<std::string>();
      if (!open_objects.back().insert(key).second) duplicate = key;
    }
    return true;
  };
  nlohmann::json value;
  try {
    value = nlohmann::json::parse(text, track);
  } catch (const nlohmann::json::exception& e) {
    // parse_error, and out_of_range for a number beyond double range (1e999).
    throw std::invalid_argument(path.string() + ": malformed JSON: " + e.what());
  }
  if (!duplicate.empty()) {
    throw std::invalid_argument(path.string() + ": key '" + duplicate +
                                "' appears twice in one object (which one is meant?)");
  }
  return value;
}

void write_json_file(const std::filesystem::path& path, const nlohmann::json& value) {
  write_file_atomically(path, value.dump(2) + "\n");
}

std::optional<std::int64_t> json_integer(const nlohmann::json& v) {
  // nlohmann reads a non-negative integer as unsigned; one beyond int64 must not wrap.
  if (v.is_number_unsigned()) {
    const std::uint64_t u = v.get<std::uint64_t>();
    if (u > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) return {};
    return static_cast<std::int64_t>(u);
  }
  if (v.is_number_integer()) return v.get<std::int64_t>();
  if (v.is_number_float()) {
    // Within ±2^62: exactly representable bounds, and far beyond any key's range.
    const double x = v.get<double>();
    if (std::isfinite(x) && x == std::floor(x) && std::fabs(x) <= 0x1p62) {
      return static_cast<std::int64_t>(x);
    }
  }
  return {};
}

double require_number(const nlohmann::json& j, const std::string& key, const std::string& what) {
  if (!j.is_object() || !j.contains(key)) {
    throw std::invalid_argument(what + ": missing key '" + key + "'");
  }
  const nlohmann::json& v = j.at(key);
  if (!v.is_number()) {
    throw std::invalid_argument(what + ": '" + key + "' must be a number, not " + v.dump());
  }
  const double x = v.get<double>();
  if (!std::isfinite(x)) throw std::invalid_argument(what + ": '" + key + "' must be finite");
  return x;
}

nlohmann::json json_number(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

}  // namespace flextune::io
