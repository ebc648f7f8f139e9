#include <flextune/io/atomic_file.hpp>
#include <flextune/io/json_file.hpp>

#include <cmath>
#include <stdexcept>

namespace flextune::io {

nlohmann::json read_json_file(const std::filesystem::path& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw std::invalid_argument(path.string() + " is a directory, not a JSON file");
  }
  const std::string text = read_file(path);
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    // parse_error, and out_of_range for a number beyond double range (1e999).
    throw std::invalid_argument(path.string() + ": malformed JSON: " + e.what());
  }
}

void write_json_file(const std::filesystem::path& path, const nlohmann::json& value) {
  write_file_atomically(path, value.dump(2) + "\n");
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

}  // namespace flextune::io
