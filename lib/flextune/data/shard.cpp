#include <flextune/data/shard.hpp>

#include <cstdint>
#include <limits>
#include <stdexcept>

namespace flextune::data {

// (index - 1) * n / count in 128 bits: n ≤ 1e7 and count ≤ n keep the product far from
// overflow in 64 bits too, but a shard is also built from a file's sidecar.
std::size_t Shard::first(std::size_t n) const {
  return static_cast<std::size_t>(static_cast<unsigned __int128>(index - 1) * n / count);
}

std::size_t Shard::end(std::size_t n) const {
  return static_cast<std::size_t>(static_cast<unsigned __int128>(index) * n / count);
}

std::string Shard::text() const {
  return std::to_string(index) + "/" + std::to_string(count);
}

void Shard::validate(std::size_t n) const {
  if (count == 0) {
    throw std::invalid_argument("shard " + text() + ": the number of parts must be >= 1");
  }
  if (index < 1 || index > count) {
    throw std::invalid_argument("shard " + text() + ": the part must be between 1 and " +
                                std::to_string(count));
  }
  if (count > n) {
    throw std::invalid_argument("shard " + text() + ": more parts than the " + std::to_string(n) +
                                " patterns (every part needs one)");
  }
}

namespace {

// A decimal integer without sign, spaces or leading '+' (std::stoul accepts all three).
bool parse_count(const std::string& text, std::size_t* value) {
  if (text.empty() || text.size() > 18) return false;
  std::size_t v = 0;
  for (char c : text) {
    if (c < '0' || c > '9') return false;
    v = v * 10 + static_cast<std::size_t>(c - '0');
  }
  *value = v;
  return true;
}

}  // namespace

Shard Shard::parse(const std::string& text, const std::string& what) {
  const auto slash = text.find('/');
  Shard s;
  if (slash == std::string::npos || !parse_count(text.substr(0, slash), &s.index) ||
      !parse_count(text.substr(slash + 1), &s.count)) {
    throw std::invalid_argument(what + ": '" + text +
                                "' is not a part i/n (two whole numbers, 1 <= i <= n)");
  }
  return s;
}

nlohmann::json shard_provenance(const Shard& s, std::size_t n) {
  return {
      {"index", s.index}, {"count", s.count}, {"first_index", s.first(n)}, {"end_index", s.end(n)}};
}

Shard shard_of(const nlohmann::json& provenance, const std::string& what) {
  if (!provenance.is_object() || !provenance.contains("shard")) return Shard{};
  const nlohmann::json& r = provenance["shard"];
  const auto whole_number = [&](const char* key) {
    if (!r.is_object() || !r.contains(key) || !r[key].is_number_integer() ||
        r[key].get<std::int64_t>() < 0) {
      throw std::invalid_argument(what +
                                  ": 'shard' must be an object with whole numbers "
                                  "index, count, first_index, end_index");
    }
    return r[key].get<std::size_t>();
  };
  Shard s{whole_number("index"), whole_number("count")};
  const std::size_t n = provenance.contains("n") && provenance["n"].is_number_integer() &&
                                provenance["n"].get<std::int64_t>() > 0
                            ? provenance["n"].get<std::size_t>()
                            : std::numeric_limits<std::size_t>::max();
  try {
    s.validate(n);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(what + ": " + e.what());
  }
  if (whole_number("first_index") != s.first(n) || whole_number("end_index") != s.end(n)) {
    throw std::invalid_argument(what + ": shard " + s.text() + " records indices [" +
                                std::to_string(whole_number("first_index")) + ", " +
                                std::to_string(whole_number("end_index")) + ") but holds [" +
                                std::to_string(s.first(n)) + ", " + std::to_string(s.end(n)) +
                                ") of n = " + std::to_string(n));
  }
  return s;
}

}  // namespace flextune::data
