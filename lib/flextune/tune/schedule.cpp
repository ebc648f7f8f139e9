#include <flextune/data/dataset.hpp>
#include <flextune/io/atomic_file.hpp>
#include <flextune/io/csv.hpp>
#include <flextune/io/json_file.hpp>
#include <flextune/io/plot.hpp>
#include <flextune/tune/run_farm.hpp>
#include <flextune/tune/schedule.hpp>
#include <flextune/util/joined.hpp>
#include <flextune/util/named.hpp>
#include <flextune/util/number_text.hpp>
#include <flextune/util/parallel_for.hpp>
#include <flextune/util/units.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace flextune::tune {

namespace {

using util::joined;
using util::number_text;

const std::vector<std::string> kGainNames = {"kp", "kd", "kvc"};

std::string shown(const nlohmann::json& v) {
  std::string text = v.dump();
  if (text.size() > 60) text = text.substr(0, 57) + "...";
  return text;
}

}  // namespace

// --- The grid -----------------------------------------------------------------------------

void GridAxis::validate(const std::string& what) const {
  const std::string at = what + " " + name + " = " + text();
  if (!std::isfinite(start) || !std::isfinite(stop) || !std::isfinite(step)) {
    throw std::invalid_argument(at + ": start, stop and step must be finite");
  }
  if (!(step > 0)) throw std::invalid_argument(at + ": the step must be > 0");
  if (!(stop >= start)) {
    throw std::invalid_argument(at + ": the stop must be >= the start (start:stop:step)");
  }
  const double steps = (stop - start) / step;
  if (!(steps <= double(kMaxSchedulePoints))) {
    throw std::invalid_argument(at + ": " + number_text(std::floor(steps) + 1) +
                                " points; a schedule has at most " +
                                std::to_string(kMaxSchedulePoints));
  }
  const double whole = std::round(steps);
  if (std::fabs(steps - whole) > 1e-9 * std::max(1.0, whole)) {
    throw std::invalid_argument(at + ": the stop must be the start plus a whole number of steps (" +
                                number_text(steps) + " steps here)");
  }
}

std::size_t GridAxis::size() const {
  return static_cast<std::size_t>(std::round((stop - start) / step)) + 1;
}

std::vector<double> GridAxis::points() const {
  const std::size_t n = size();
  std::vector<double> out(n);
  for (std::size_t i = 0; i + 1 < n; ++i) out[i] = start + double(i) * step;
  out[n - 1] = stop;  // exactly the stop, whatever the rounding of the steps
  return out;
}

std::string GridAxis::text() const {
  return io::format_number(start) + ":" + io::format_number(stop) + ":" + io::format_number(step);
}

GridAxis GridAxis::parse(const std::string& name, const std::string& text,
                         const std::string& what) {
  std::vector<std::string> parts;
  std::stringstream in(text);
  for (std::string part; std::getline(in, part, ':');) parts.push_back(part);
  if (!text.empty() && text.back() == ':') parts.emplace_back();
  std::vector<double> values;
  for (const std::string& part : parts) {
    if (const std::optional<double> v = util::parse_double(part)) values.push_back(*v);
  }
  if (parts.size() != 3 || values.size() != 3) {
    throw std::invalid_argument(what + " " + name + " = '" + text +
                                "': must be start:stop:step, three numbers (stop included)");
  }
  GridAxis axis{name, values[0], values[1], values[2]};
  axis.validate(what);
  return axis;
}

void ScheduleGrid::validate(const std::string& what) const {
  theta_ref_deg.validate(what);
  payload_kg.validate(what);
  if (size() > kMaxSchedulePoints) {
    throw std::invalid_argument(what + ": " + std::to_string(theta_ref_deg.size()) + " x " +
                                std::to_string(payload_kg.size()) + " = " + std::to_string(size()) +
                                " points; a schedule has at most " +
                                std::to_string(kMaxSchedulePoints));
  }
  for (double deg : theta_ref_deg.points()) {
    if (!(std::fabs(deg) >= kMinAbsThetaRef_deg && std::fabs(deg) <= kMaxAbsThetaRef_deg)) {
      throw std::invalid_argument(
          what + " theta_ref_deg = " + theta_ref_deg.text() + ": the point " + number_text(deg) +
          " is no step the tuner accepts (|theta_ref_deg| must be in [" +
          number_text(kMinAbsThetaRef_deg) + ", " + number_text(kMaxAbsThetaRef_deg) + "])");
    }
  }
  if (payload_kg.start < 0) {
    throw std::invalid_argument(what + " payload_kg = " + payload_kg.text() +
                                ": the payload must be >= 0 at every point");
  }
}

nlohmann::json ScheduleGrid::to_json() const {
  return {{"theta_ref_deg", theta_ref_deg.text()}, {"payload_kg", payload_kg.text()}};
}

ScheduleGrid parse_schedule_grid(const nlohmann::json& j, const std::string& path) {
  if (!j.is_object()) {
    throw std::invalid_argument(path +
                                " must be an object {\"theta_ref_deg\": \"start:stop:step\", "
                                "\"payload_kg\": \"start:stop:step\"}, not " +
                                shown(j));
  }
  for (const auto& [key, value] : j.items()) {
    if (key != "theta_ref_deg" && key != "payload_kg") {
      throw std::invalid_argument(path + ": unknown key '" + key +
                                  "' (expected theta_ref_deg, payload_kg)");
    }
  }
  ScheduleGrid grid;
  for (const char* name : {"theta_ref_deg", "payload_kg"}) {
    const std::string at = path + "." + name;
    if (!j.contains(name)) {
      throw std::invalid_argument(path + ": missing '" + name +
                                  "' (a schedule's grid gives both axes as \"start:stop:step\")");
    }
    if (!j[name].is_string()) {
      throw std::invalid_argument(at + " must be a string \"start:stop:step\", not " +
                                  shown(j[name]));
    }
    GridAxis axis = GridAxis::parse(name, j[name].get<std::string>(), path);
    (std::string(name) == "theta_ref_deg" ? grid.theta_ref_deg : grid.payload_kg) = axis;
  }
  grid.validate(path);
  return grid;
}

ScheduleGrid parse_grid_items(const std::vector<std::string>& items, const std::string& what) {
  ScheduleGrid grid;
  bool have_theta = false, have_payload = false;
  for (const std::string& item : items) {
    const std::size_t eq = item.find('=');
    const std::string name = eq == std::string::npos ? item : item.substr(0, eq);
    if (eq == std::string::npos || (name != "theta_ref_deg" && name != "payload_kg")) {
      throw std::invalid_argument(what + ": '" + item +
                                  "' is not theta_ref_deg=start:stop:step or "
                                  "payload_kg=start:stop:step");
    }
    bool& have = name == "theta_ref_deg" ? have_theta : have_payload;
    if (have) throw std::invalid_argument(what + ": " + name + " given twice");
    have = true;
    (name == "theta_ref_deg" ? grid.theta_ref_deg : grid.payload_kg) =
        GridAxis::parse(name, item.substr(eq + 1), what);
  }
  if (!have_theta || !have_payload) {
    throw std::invalid_argument(what +
                                ": give both axes, theta_ref_deg=start:stop:step and "
                                "payload_kg=start:stop:step (missing " +
                                std::string(have_theta ? "payload_kg" : "theta_ref_deg") + ")");
  }
  grid.validate(what);
  return grid;
}

// --- Names and options --------------------------------------------------------------------

namespace {

constexpr util::Named<KvcInterpolation> kKvcInterpolations[] = {
    {KvcInterpolation::linear, "linear", "bilinear in Kvc"},
    {KvcInterpolation::log_offset, "log(kvc + 20000)", "bilinear in log(Kvc + 2e4)"},
};
constexpr util::Named<Refinement> kRefinements[] = {
    {Refinement::every_point, "every-point", "the strategy as it is at every point"},
    {Refinement::where_disagree, "where-disagree",
     "the surrogate strategy, refined where the oracle disagrees"},
};

}  // namespace

std::string_view kvc_interpolation_name(KvcInterpolation mode) {
  return util::entry_of(kKvcInterpolations, mode).name;
}

std::string_view refinement_name(Refinement refinement) {
  return util::entry_of(kRefinements, refinement).name;
}

void ScheduleOptions::validate() const {
  if (threads > 256) {
    throw std::invalid_argument("ScheduleOptions::threads = " + std::to_string(threads) +
                                ": must be <= 256 (0: one per core)");
  }
  if (!(disagreement_tolerance > 0 && disagreement_tolerance <= 10)) {
    throw std::invalid_argument("ScheduleOptions::disagreement_tolerance = " +
                                number_text(disagreement_tolerance) + ": must be in (0, 10]");
  }
}

// --- Interpolation ------------------------------------------------------------------------

double ScheduleEvaluation::gain(const std::string& name) const {
  for (std::size_t k = 0; k < gain_names.size(); ++k) {
    if (gain_names[k] == name) return gains[k];
  }
  throw std::invalid_argument("no gain '" + name + "' (gains: " + joined(gain_names) + ")");
}

nlohmann::json ScheduleEvaluation::to_json() const {
  nlohmann::json g = nlohmann::json::object();
  for (std::size_t k = 0; k < gains.size(); ++k) g[gain_names[k]] = gains[k];
  nlohmann::json c = nlohmann::json::array();
  for (const Corner& corner : corners) {
    c.push_back({{"index", corner.index},
                 {"theta_ref_deg", corner.theta_ref_deg},
                 {"payload_kg", corner.payload_kg},
                 {"weight", corner.weight}});
  }
  return {
      {"theta_ref_deg", theta_ref_deg}, {"payload_kg", payload_kg}, {"gains", g}, {"corners", c}};
}

const SchedulePoint& Schedule::at(std::size_t i_theta, std::size_t j_payload) const {
  return points.at(i_theta * grid.payload_kg.size() + j_payload);
}

std::size_t Schedule::feasible_count() const {
  return static_cast<std::size_t>(std::count_if(points.begin(), points.end(),
                                                [](const SchedulePoint& p) { return p.feasible; }));
}

namespace {

// The cell of `axis` holding x: the lower index and the fraction t in [0, 1] towards the
// next point (a one-point axis: index 0, t = 0).
void locate(const GridAxis& axis, double x, std::size_t* lower, double* t) {
  const std::vector<double> p = axis.points();
  if (!std::isfinite(x)) {
    throw std::invalid_argument(axis.name + " = " + number_text(x) + ": must be finite");
  }
  if (x < p.front() || x > p.back()) {
    throw std::invalid_argument(axis.name + " = " + number_text(x) +
                                " is outside the schedule's grid [" + number_text(p.front()) +
                                ", " + number_text(p.back()) + "]");
  }
  if (p.size() == 1) {
    *lower = 0;
    *t = 0;
    return;
  }
  std::size_t i = static_cast<std::size_t>(std::upper_bound(p.begin(), p.end(), x) - p.begin());
  i = std::min(std::max<std::size_t>(i, 1), p.size() - 1) - 1;  // p[i] <= x <= p[i + 1]
  *lower = i;
  *t = (x - p[i]) / (p[i + 1] - p[i]);  // exactly 0 at p[i], exactly 1 at p[i + 1]
}

std::string point_text(const SchedulePoint& p) {
  return "theta_ref_deg " + number_text(p.theta_ref_deg) + ", payload_kg " +
         number_text(p.payload_kg);
}

}  // namespace

ScheduleEvaluation Schedule::evaluate(double theta_ref_deg, double payload_kg) const {
  std::size_t i = 0, j = 0;
  double t = 0, u = 0;
  locate(grid.theta_ref_deg, theta_ref_deg, &i, &t);
  locate(grid.payload_kg, payload_kg, &j, &u);
  ScheduleEvaluation out;
  out.theta_ref_deg = theta_ref_deg;
  out.payload_kg = payload_kg;
  out.gain_names = gain_names;
  const std::size_t np = grid.payload_kg.size();
  for (const auto& [di, wi] : {std::pair<std::size_t, double>{0, 1 - t}, {1, t}}) {
    for (const auto& [dj, wj] : {std::pair<std::size_t, double>{0, 1 - u}, {1, u}}) {
      const double w = wi * wj;
      if (w > 0) {
        const SchedulePoint& p = points.at((i + di) * np + (j + dj));
        out.corners.push_back({(i + di) * np + (j + dj), p.theta_ref_deg, p.payload_kg, w});
      }
    }
  }
  for (const auto& c : out.corners) {
    const SchedulePoint& p = points[c.index];
    if (!p.feasible) {
      throw ScheduleInfeasible(
          "the grid point " + point_text(p) + " (weight " + number_text(c.weight) +
          " at theta_ref_deg " + number_text(theta_ref_deg) + ", payload_kg " +
          number_text(payload_kg) +
          ") was not feasible when the schedule was built: no gains are interpolated from it");
    }
  }
  for (std::size_t k = 0; k < gain_names.size(); ++k) {
    if (out.corners.size() == 1) {  // a grid point: its gains exactly
      out.gains.push_back(points[out.corners[0].index].gains[k]);
      continue;
    }
    const bool log_kvc =
        gain_names[k] == "kvc" && kvc_interpolation == KvcInterpolation::log_offset;
    double y = 0;
    for (const auto& c : out.corners) {
      const double v = points[c.index].gains[k];
      y += c.weight * (log_kvc ? std::log(v + kScheduleKvcLogOffset) : v);
    }
    out.gains.push_back(log_kvc ? std::exp(y) - kScheduleKvcLogOffset : y);
  }
  return out;
}

// --- Validation and files -----------------------------------------------------------------

void Schedule::validate(const std::string& source) const {
  const auto refuse = [&](const std::string& message) {
    throw std::invalid_argument(source + ": " + message);
  };
  grid.validate(source + ": grid");
  if (gain_names != kGainNames) {
    refuse("gain_names must be [\"kp\", \"kd\", \"kvc\"], not " +
           nlohmann::json(gain_names).dump());
  }
  if (tuned_gains.empty()) refuse("tuned_gains is empty (a schedule tunes at least one gain)");
  for (const std::string& g : tuned_gains) {
    if (std::count(tuned_gains.begin(), tuned_gains.end(), g) != 1 ||
        std::find(kGainNames.begin(), kGainNames.end(), g) == kGainNames.end()) {
      refuse("tuned_gains " + nlohmann::json(tuned_gains).dump() +
             ": each must be one of kp, kd, kvc, once");
    }
  }
  if (points.size() != grid.size()) {
    refuse(std::to_string(points.size()) + " points for a grid of " +
           std::to_string(grid.theta_ref_deg.size()) + " x " +
           std::to_string(grid.payload_kg.size()) + " = " + std::to_string(grid.size()));
  }
  const std::vector<double> th = grid.theta_ref_deg.points(), mt = grid.payload_kg.points();
  for (std::size_t k = 0; k < points.size(); ++k) {
    const SchedulePoint& p = points[k];
    const std::string at = "points[" + std::to_string(k) + "]";
    const double want_th = th[k / mt.size()], want_mt = mt[k % mt.size()];
    if (p.theta_ref_deg != want_th || p.payload_kg != want_mt) {
      refuse(at + " is at theta_ref_deg " + number_text(p.theta_ref_deg) + ", payload_kg " +
             number_text(p.payload_kg) + ": the grid's point " + std::to_string(k) +
             " (theta_ref_deg-major) is " + number_text(want_th) + ", " + number_text(want_mt));
    }
    if (p.gains.size() != gain_names.size()) refuse(at + ".gains: wrong count");
    for (std::size_t g = 0; g < p.gains.size(); ++g) {
      const std::string gat = at + ".gains." + gain_names[g] + " = " + number_text(p.gains[g]);
      if (!std::isfinite(p.gains[g])) refuse(gat + ": must be finite");
      if (std::fabs(p.gains[g]) > gain_cap(gain_names[g])) {
        refuse(gat + ": |value| must be <= " + number_text(gain_cap(gain_names[g])));
      }
      if (gain_names[g] == "kvc" && kvc_interpolation == KvcInterpolation::log_offset &&
          !(p.gains[g] + kScheduleKvcLogOffset > 0)) {
        refuse(gat + ": the interpolation in log(kvc + 20000) needs kvc > -20000");
      }
    }
  }
}

nlohmann::json Schedule::to_json() const {
  nlohmann::json axes = nlohmann::json::object();
  for (const GridAxis* a : {&grid.theta_ref_deg, &grid.payload_kg}) {
    axes[a->name] = {
        {"start", a->start}, {"stop", a->stop}, {"step", a->step}, {"points", a->points()}};
  }
  nlohmann::json list = nlohmann::json::array();
  for (const SchedulePoint& p : points) {
    nlohmann::json g = nlohmann::json::object();
    for (std::size_t k = 0; k < p.gains.size(); ++k) g[gain_names[k]] = p.gains[k];
    nlohmann::json req = nlohmann::json::object();
    for (const RequirementCheck& r : p.requirements) {
      req[r.metric] = {{"bound", r.upper_bound},
                       {"oracle", io::json_number(r.oracle)},
                       {"surrogate", io::json_number(r.surrogate)},
                       {"margin", io::json_number(r.margin)},
                       {"holds", r.holds}};
    }
    list.push_back({{"theta_ref_deg", p.theta_ref_deg},
                    {"payload_kg", p.payload_kg},
                    {"gains", g},
                    {"objective_oracle", io::json_number(p.objective_oracle)},
                    {"objective_surrogate", io::json_number(p.objective_surrogate)},
                    {"feasible", p.feasible},
                    {"stable", p.stable},
                    {"settled", p.settled},
                    {"requirements", req},
                    {"oracle_evaluations", p.oracle_evaluations},
                    {"surrogate_evaluations", p.surrogate_evaluations},
                    {"wall_time_s", p.wall_time_s},
                    {"strategy", p.strategy},
                    {"refined", p.refined},
                    {"fallback", p.fallback},
                    {"notes", p.notes}});
  }
  return {
      {"format", kScheduleFormat},
      {"format_version", kScheduleFormatVersion},
      {"flextune_version", data::kFlextuneVersion},
      {"grid", axes},
      {"gain_names", gain_names},
      {"tuned_gains", tuned_gains},
      {"interpolation",
       {{"method", "bilinear"}, {"kvc", std::string(kvc_interpolation_name(kvc_interpolation))}}},
      {"study", study},
      {"study_source", study_source},
      {"strategy", strategy},
      {"refinement", refinement},
      {"threads", threads},
      {"wall_time_s", wall_time_s},
      {"oracle_evaluations", oracle_evaluations},
      {"surrogate_evaluations", surrogate_evaluations},
      {"feasible_points", feasible_count()},
      {"points", list}};
}

namespace {

// Reads one schedule file, every message led by the source and naming the key's path.
class FileReader {
 public:
  explicit FileReader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void refuse(const std::string& message) const {
    throw std::invalid_argument(source_ + ": " + message);
  }
  void only_keys(const nlohmann::json& v, const std::string& path,
                 const std::vector<std::string>& keys) const {
    const std::string at = path.empty() ? "" : path + ": ";
    if (!v.is_object()) refuse(path + " must be an object, not " + shown(v));
    for (const auto& [key, value] : v.items()) {
      if (std::find(keys.begin(), keys.end(), key) == keys.end()) {
        refuse(at + "unknown key '" + key + "' (expected " + joined(keys) + ")");
      }
    }
    for (const std::string& key : keys) {
      if (!v.contains(key)) refuse(at + "missing '" + key + "'");
    }
  }
  static std::string at(const std::string& path, const std::string& key) {
    return path.empty() ? key : path + "." + key;
  }
  double number(const nlohmann::json& v, const std::string& path) const {
    if (!v.is_number()) refuse(path + " = " + shown(v) + ": must be a number");
    return v.get<double>();
  }
  // A number, or null for +∞ or NaN (as to_json writes them).
  double number_or(const nlohmann::json& v, const std::string& path, double null_value) const {
    return v.is_null() ? null_value : number(v, path);
  }
  long count(const nlohmann::json& v, const std::string& path) const {
    if (!v.is_number_integer() || v.get<std::int64_t>() < 0) {
      refuse(path + " = " + shown(v) + ": must be an integer >= 0");
    }
    return static_cast<long>(v.get<std::int64_t>());
  }
  bool boolean(const nlohmann::json& v, const std::string& path) const {
    if (!v.is_boolean()) refuse(path + " = " + shown(v) + ": must be true or false");
    return v.get<bool>();
  }
  std::string text(const nlohmann::json& v, const std::string& path) const {
    if (!v.is_string()) refuse(path + " = " + shown(v) + ": must be a string");
    return v.get<std::string>();
  }
  std::vector<std::string> texts(const nlohmann::json& v, const std::string& path) const {
    if (!v.is_array()) refuse(path + " = " + shown(v) + ": must be an array of strings");
    std::vector<std::string> out;
    for (std::size_t k = 0; k < v.size(); ++k) {
      out.push_back(text(v[k], path + "[" + std::to_string(k) + "]"));
    }
    return out;
  }

 private:
  std::string source_;
};

}  // namespace

Schedule Schedule::from_json(const nlohmann::json& j, const std::string& source) {
  const FileReader in(source);
  if (!j.is_object()) in.refuse("a schedule must be a JSON object, not " + shown(j));
  if (!j.contains("format") || j["format"] != kScheduleFormat) {
    in.refuse("format = " + (j.contains("format") ? shown(j["format"]) : std::string("missing")) +
              ": not a schedule file (format \"" + kScheduleFormat + "\")");
  }
  in.only_keys(
      j, "",
      {"format", "format_version", "flextune_version", "grid", "gain_names", "tuned_gains",
       "interpolation", "study", "study_source", "strategy", "refinement", "threads", "wall_time_s",
       "oracle_evaluations", "surrogate_evaluations", "feasible_points", "points"});
  if (j["format_version"] != kScheduleFormatVersion) {
    in.refuse("format_version = " + shown(j["format_version"]) + ": this flextune reads " +
              std::to_string(kScheduleFormatVersion));
  }
  Schedule s;
  for (const char* name : {"theta_ref_deg", "payload_kg"}) {
    in.only_keys(j["grid"], "grid", {"theta_ref_deg", "payload_kg"});
    const std::string path = FileReader::at("grid", name);
    const nlohmann::json& a = j["grid"][name];
    in.only_keys(a, path, {"start", "stop", "step", "points"});
    GridAxis axis{name, in.number(a["start"], path + ".start"),
                  in.number(a["stop"], path + ".stop"), in.number(a["step"], path + ".step")};
    axis.validate(source + ": grid");
    const std::vector<double> want = axis.points();
    if (!a["points"].is_array() || a["points"].size() != want.size()) {
      in.refuse(path + ".points = " + shown(a["points"]) + ": must list the " +
                std::to_string(want.size()) + " points of " + axis.text());
    }
    for (std::size_t k = 0; k < want.size(); ++k) {
      const std::string pk = path + ".points[" + std::to_string(k) + "]";
      if (in.number(a["points"][k], pk) != want[k]) {
        in.refuse(pk + " = " + shown(a["points"][k]) + ": the axis " + axis.text() + " has " +
                  io::format_number(want[k]) + " there");
      }
    }
    (std::string(name) == "theta_ref_deg" ? s.grid.theta_ref_deg : s.grid.payload_kg) = axis;
  }
  s.gain_names = in.texts(j["gain_names"], "gain_names");
  s.tuned_gains = in.texts(j["tuned_gains"], "tuned_gains");
  in.only_keys(j["interpolation"], "interpolation", {"method", "kvc"});
  if (j["interpolation"]["method"] != "bilinear") {
    in.refuse("interpolation.method = " + shown(j["interpolation"]["method"]) +
              ": must be \"bilinear\"");
  }
  const std::string kvc = in.text(j["interpolation"]["kvc"], "interpolation.kvc");
  const auto* mode = util::entry_named(kKvcInterpolations, kvc);
  if (mode == nullptr) {
    std::string names;
    for (const std::string& n : util::names_of(kKvcInterpolations)) {
      names += (names.empty() ? "\"" : " or \"") + n + "\"";
    }
    in.refuse("interpolation.kvc = \"" + kvc + "\": must be " + names);
  }
  s.kvc_interpolation = mode->value;
  if (!j["study"].is_object()) in.refuse("study = " + shown(j["study"]) + ": must be an object");
  s.study = j["study"];
  s.study_source = in.text(j["study_source"], "study_source");
  s.strategy = in.text(j["strategy"], "strategy");
  s.refinement = in.text(j["refinement"], "refinement");
  s.threads = static_cast<unsigned>(in.count(j["threads"], "threads"));
  s.wall_time_s = in.number(j["wall_time_s"], "wall_time_s");
  s.oracle_evaluations = in.count(j["oracle_evaluations"], "oracle_evaluations");
  s.surrogate_evaluations = in.count(j["surrogate_evaluations"], "surrogate_evaluations");
  if (!j["points"].is_array()) in.refuse("points = " + shown(j["points"]) + ": must be an array");
  for (std::size_t k = 0; k < j["points"].size(); ++k) {
    const std::string path = "points[" + std::to_string(k) + "]";
    const nlohmann::json& v = j["points"][k];
    in.only_keys(
        v, path,
        {"theta_ref_deg", "payload_kg", "gains", "objective_oracle", "objective_surrogate",
         "feasible", "stable", "settled", "requirements", "oracle_evaluations",
         "surrogate_evaluations", "wall_time_s", "strategy", "refined", "fallback", "notes"});
    SchedulePoint p;
    p.theta_ref_deg = in.number(v["theta_ref_deg"], path + ".theta_ref_deg");
    p.payload_kg = in.number(v["payload_kg"], path + ".payload_kg");
    in.only_keys(v["gains"], path + ".gains", s.gain_names);
    for (const std::string& g : s.gain_names) {
      p.gains.push_back(in.number(v["gains"][g], path + ".gains." + g));
    }
    p.objective_oracle = in.number_or(v["objective_oracle"], path + ".objective_oracle",
                                      std::numeric_limits<double>::infinity());
    p.objective_surrogate = in.number_or(v["objective_surrogate"], path + ".objective_surrogate",
                                         std::numeric_limits<double>::quiet_NaN());
    p.feasible = in.boolean(v["feasible"], path + ".feasible");
    p.stable = in.boolean(v["stable"], path + ".stable");
    p.settled = in.boolean(v["settled"], path + ".settled");
    if (p.feasible && !(p.settled && std::isfinite(p.objective_oracle))) {
      in.refuse(path +
                ".feasible = true: a feasible point is settled with a finite "
                "objective_oracle");
    }
    if (!v["requirements"].is_object()) {
      in.refuse(path + ".requirements = " + shown(v["requirements"]) + ": must be an object");
    }
    for (const auto& [metric, r] : v["requirements"].items()) {
      const std::string rp = path + ".requirements." + metric;
      in.only_keys(r, rp, {"bound", "oracle", "surrogate", "margin", "holds"});
      const double nan = std::numeric_limits<double>::quiet_NaN();
      p.requirements.push_back({metric, in.number(r["bound"], rp + ".bound"),
                                in.number_or(r["oracle"], rp + ".oracle", nan),
                                in.number_or(r["surrogate"], rp + ".surrogate", nan),
                                in.number_or(r["margin"], rp + ".margin", nan),
                                in.boolean(r["holds"], rp + ".holds")});
      if (p.feasible && !p.requirements.back().holds) {
        in.refuse(rp + ".holds = false at a point marked feasible");
      }
    }
    p.oracle_evaluations = in.count(v["oracle_evaluations"], path + ".oracle_evaluations");
    p.surrogate_evaluations = in.count(v["surrogate_evaluations"], path + ".surrogate_evaluations");
    p.wall_time_s = in.number(v["wall_time_s"], path + ".wall_time_s");
    p.strategy = in.text(v["strategy"], path + ".strategy");
    p.refined = in.boolean(v["refined"], path + ".refined");
    p.fallback = in.text(v["fallback"], path + ".fallback");
    p.notes = in.texts(v["notes"], path + ".notes");
    s.points.push_back(std::move(p));
  }
  s.validate(source);
  if (j["feasible_points"] != s.feasible_count()) {
    in.refuse("feasible_points = " + shown(j["feasible_points"]) + ": the points hold " +
              std::to_string(s.feasible_count()) + " feasible ones");
  }
  return s;
}

Schedule Schedule::load(const std::filesystem::path& path) {
  return from_json(io::read_json_file(path), path.string());
}

void Schedule::save(const std::filesystem::path& path) const {
  io::write_json_file(path, to_json());
}

std::string Schedule::csv() const {
  io::CsvTable t;
  t.header = {"theta_ref_deg", "payload_kg"};
  for (const std::string& g : gain_names) t.header.push_back(g);
  for (const char* c :
       {"objective_oracle", "objective_surrogate", "feasible", "stable", "settled"}) {
    t.header.emplace_back(c);
  }
  std::vector<std::string> metrics;
  if (!points.empty()) {
    for (const RequirementCheck& r : points.front().requirements) metrics.push_back(r.metric);
  }
  for (const std::string& m : metrics) t.header.push_back(m + "_margin");
  for (const char* c : {"oracle_evaluations", "surrogate_evaluations", "wall_time_s", "refined"}) {
    t.header.emplace_back(c);
  }
  for (const SchedulePoint& p : points) {
    std::vector<std::string> row = {io::format_number(p.theta_ref_deg),
                                    io::format_number(p.payload_kg)};
    for (double g : p.gains) row.push_back(io::format_number(g));
    row.push_back(io::format_number(p.objective_oracle));
    row.push_back(io::format_number(p.objective_surrogate));
    for (bool b : {p.feasible, p.stable, p.settled}) row.emplace_back(b ? "1" : "0");
    for (const std::string& m : metrics) {
      double margin = std::numeric_limits<double>::quiet_NaN();
      for (const RequirementCheck& r : p.requirements) {
        if (r.metric == m) margin = r.margin;
      }
      row.push_back(io::format_number(margin));
    }
    row.push_back(std::to_string(p.oracle_evaluations));
    row.push_back(std::to_string(p.surrogate_evaluations));
    row.push_back(io::format_number(p.wall_time_s));
    row.emplace_back(p.refined ? "1" : "0");
    t.rows.push_back(std::move(row));
  }
  return io::format_csv(t);
}

void Schedule::save_csv(const std::filesystem::path& path) const {
  io::write_file_atomically(path, csv());
}

std::string Schedule::brief_report() const {
  std::ostringstream out;
  out << "schedule: theta_ref_deg " << grid.theta_ref_deg.text() << " x payload_kg "
      << grid.payload_kg.text() << " (" << grid.theta_ref_deg.size() << " x "
      << grid.payload_kg.size() << " points), tuned " << joined(tuned_gains) << "\n";
  out << "feasible: " << feasible_count() << " of " << points.size() << " points\n";
  std::size_t refined_points = 0;
  for (const SchedulePoint& p : points) refined_points += p.refined ? 1 : 0;
  out << "cost: " << oracle_evaluations << " oracle and " << surrogate_evaluations
      << " surrogate evaluations, " << number_text(wall_time_s) << " s on " << threads
      << " threads (" << strategy;
  if (refinement == refinement_name(Refinement::where_disagree)) {
    out << ", refined where the surrogate disagreed: " << refined_points << " points";
  }
  out << ")\n";
  for (const SchedulePoint& p : points) {
    if (p.feasible) continue;
    out << "NOT FEASIBLE at " << point_text(p) << ": "
        << (!p.stable    ? "unstable"
            : !p.settled ? "not settled"
                         : "requirements violated");
    for (const RequirementCheck& r : p.requirements) {
      if (!r.holds) {
        out << " " << r.metric << " "
            << (std::isnan(r.oracle) ? std::string("not reached") : number_text(r.oracle)) << " > "
            << number_text(r.upper_bound) << ";";
      }
    }
    out << "\n";
  }
  out << "interpolation: bilinear in (theta_ref_deg, payload_kg), kvc "
      << kvc_interpolation_name(kvc_interpolation) << "\n";
  return out.str();
}

// --- Building -----------------------------------------------------------------------------

namespace {

// A point's record from its tuning (the fixed gains from the request's task).
SchedulePoint point_from(const TuneRequest& r, const TuneSummary& s, double theta_deg,
                         double payload_kg) {
  SchedulePoint p;
  p.theta_ref_deg = theta_deg;
  p.payload_kg = payload_kg;
  control::Gains g = r.task.gains;
  for (std::size_t k = 0; k < s.gain_names.size() && k < s.gains.size(); ++k) {
    set_gain(g, s.gain_names[k], s.gains[k]);
  }
  for (const std::string& name : kGainNames) p.gains.push_back(get_gain(g, name));
  p.objective_oracle = s.objective_oracle;
  p.objective_surrogate = s.objective_surrogate;
  p.feasible = s.feasible;
  p.stable = s.stable;
  p.settled = s.settled;
  p.requirements = s.requirements;
  p.oracle_evaluations = s.oracle_evaluations;
  p.surrogate_evaluations = s.surrogate_evaluations;
  p.wall_time_s = s.wall_time_s;
  p.strategy = std::string(strategy_name(s.strategy));
  p.fallback = std::string(fallback_name(s.fallback));
  p.notes = s.notes;
  return p;
}

SchedulePoint tune_point(const TuneRequest& base, const ScheduleOptions& options, double theta_deg,
                         double payload_kg) {
  TuneRequest r = base;
  r.task.theta_ref_rad = util::deg_to_rad(theta_deg);
  r.task.payload_mass_kg = payload_kg;
  r.arm.payload_mass_kg = payload_kg;
  if (options.refinement == Refinement::where_disagree &&
      r.strategy == Strategy::surrogate_then_oracle) {
    TuneRequest first = r;
    first.strategy = Strategy::surrogate;
    const TuneSummary a = tune(first);
    const double disagreement =
        std::fabs(a.objective_oracle - a.objective_surrogate) / std::fabs(a.objective_oracle);
    if (a.feasible && disagreement <= options.disagreement_tolerance) {
      return point_from(r, a, theta_deg, payload_kg);
    }
    SchedulePoint p = point_from(r, tune(r), theta_deg, payload_kg);
    p.refined = true;
    p.oracle_evaluations += a.oracle_evaluations;
    p.surrogate_evaluations += a.surrogate_evaluations;
    p.wall_time_s += a.wall_time_s;
    return p;
  }
  return point_from(r, tune(r), theta_deg, payload_kg);
}

// Every grid point inside the model's θref and Mt range, named by the axis.
void check_grid_in_model(const ScheduleGrid& grid, const surrogate::Model& model) {
  const auto& names = model.input_names();
  for (const GridAxis* a : {&grid.theta_ref_deg, &grid.payload_kg}) {
    const auto it = std::find(names.begin(), names.end(), a->name);
    if (it == names.end()) continue;  // tune() refuses a model without the task's inputs
    const auto k = static_cast<std::size_t>(it - names.begin());
    const double lo = model.input_lower()[k], hi = model.input_upper()[k];
    if (a->start < lo || a->stop > hi) {
      throw std::invalid_argument("the schedule's grid " + a->name + " = " + a->text() +
                                  " reaches outside the surrogate's domain [" + number_text(lo) +
                                  ", " + number_text(hi) +
                                  "] (without --model the default surrogate is built for the "
                                  "grid; or narrow the grid)");
    }
  }
}

}  // namespace

Schedule build_schedule(const Study& study, const ScheduleGrid& grid,
                        const ScheduleOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  options.validate();
  grid.validate("schedule grid");
  if (!study.uncertainty.empty()) {
    throw std::invalid_argument(
        "uncertain: a schedule tunes the nominal plant at every grid point; robust tuning over "
        "an uncertainty set per grid point is not available (leave out 'uncertain' and "
        "'robust', or tune one task with tune --study)");
  }
  const TuneRequest& base = study.request;
  base.validate();
  for (double kg : {grid.payload_kg.start, grid.payload_kg.stop}) {
    plant::ArmParams arm = base.arm;
    arm.payload_mass_kg = kg;
    if (const std::string why = arm.validation_error(); !why.empty()) {
      throw std::invalid_argument("the schedule's grid payload_kg = " + grid.payload_kg.text() +
                                  ": " + why);
    }
  }
  if (uses_surrogate(base.strategy) && base.model != nullptr) {
    check_grid_in_model(grid, *base.model);
  }
  if (options.kvc_interpolation == KvcInterpolation::log_offset) {
    for (std::size_t k = 0; k < base.gains.size(); ++k) {
      if (base.gains[k] == "kvc" && !(base.lower[k] + kScheduleKvcLogOffset > 0)) {
        throw std::invalid_argument("gains.kvc.min = " + number_text(base.lower[k]) +
                                    ": the schedule interpolates in log(kvc + 20000), which "
                                    "needs kvc > -20000 (use the linear interpolation)");
      }
    }
    if (!(base.task.gains.kvc_V_s_per_m2 + kScheduleKvcLogOffset > 0)) {
      throw std::invalid_argument("gains.kvc = " + number_text(base.task.gains.kvc_V_s_per_m2) +
                                  ": the schedule interpolates in log(kvc + 20000), which "
                                  "needs kvc > -20000 (use the linear interpolation)");
    }
  }

  Schedule s;
  s.grid = grid;
  s.tuned_gains = base.gains;
  s.kvc_interpolation = options.kvc_interpolation;
  s.study = study.source;
  s.study_source = study.source_name;
  s.strategy = std::string(strategy_name(base.strategy));
  s.refinement = std::string(refinement_name(options.refinement));
  const std::size_t n = grid.size();
  s.points.resize(n);
  const std::vector<double> th = grid.theta_ref_deg.points(), mt = grid.payload_kg.points();
  unsigned threads = options.threads != 0 ? options.threads : oracle_threads();
  threads = static_cast<unsigned>(std::clamp<std::size_t>(threads, 1, n));
  s.threads = threads;

  std::mutex mutex;  // guards done and the progress callback
  std::size_t done = 0;
  util::parallel_for(n, threads, [&](std::size_t k) {
    s.points[k] = tune_point(base, options, th[k / mt.size()], mt[k % mt.size()]);
    const std::lock_guard<std::mutex> lock(mutex);
    ++done;
    if (options.progress) options.progress(done, n);
  });

  for (const SchedulePoint& p : s.points) {
    s.oracle_evaluations += p.oracle_evaluations;
    s.surrogate_evaluations += p.surrogate_evaluations;
  }
  s.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return s;
}

DefaultSurrogateOptions default_surrogate_options(const TuneRequest& request,
                                                  const ScheduleGrid& grid) {
  grid.validate("schedule grid");
  // The request at the grid's lower corner gives the outputs, the oracle and a domain that
  // holds it; the upper corner is then added to the task's two ranges.
  TuneRequest corner = request;
  corner.task.theta_ref_rad = util::deg_to_rad(grid.theta_ref_deg.start);
  corner.task.payload_mass_kg = grid.payload_kg.start;
  DefaultSurrogateOptions o = default_surrogate_options(corner);
  for (const GridAxis* a : {&grid.theta_ref_deg, &grid.payload_kg}) {
    data::Variable& v = o.domain.variables[o.domain.index(a->name)];
    v.lower = std::min(v.lower, a->start);
    v.upper = std::max(v.upper, a->stop);
  }
  o.arm.payload_mass_kg = request.task.payload_mass_kg;
  return o;
}

void plot_schedule(const Schedule& schedule, const std::filesystem::path& output) {
  io::PlotRequest p;
  p.output = output;
  p.width_px = 1400;
  p.height_px = 600;
  io::PlotData cells{"cells", {}}, bad{"infeasible", {}};
  const std::size_t kvc = 2;  // gain_names: kp, kd, kvc
  for (const SchedulePoint& q : schedule.points) {
    const double j = std::isfinite(q.objective_oracle) && q.objective_oracle > 0
                         ? q.objective_oracle
                         : std::numeric_limits<double>::quiet_NaN();
    cells.rows.push_back({q.theta_ref_deg, q.payload_kg, q.gains[kvc], j});
    if (!q.feasible) bad.rows.push_back({q.theta_ref_deg, q.payload_kg});
  }
  p.data = {cells};
  if (!bad.rows.empty()) p.data.push_back(bad);
  // `with image` needs two points along each axis; a one-point axis is drawn as squares.
  const bool image = schedule.grid.theta_ref_deg.size() > 1 && schedule.grid.payload_kg.size() > 1;
  const auto layer = [&](const std::string& column, const std::string& label_format) {
    std::string s = "plot $cells using 1:2:" + column +
                    (image ? " with image notitle" : " with points pt 5 ps 6 lc palette notitle") +
                    ", $cells using 1:2:(sprintf('" + label_format + "', $" + column +
                    ")) with labels font ',9' notitle";
    if (!bad.rows.empty()) {
      s += ", $infeasible using 1:2 with points pt 2 ps 4 lw 2 lc rgb 'black' notitle";
    }
    return s + "\n";
  };
  // Each axis spans its cells (a one-point axis: a small interval around its point).
  const auto range = [](const GridAxis& a) {
    const double half = a.size() > 1 ? a.step / 2 : std::max(0.05 * std::fabs(a.start), 1e-3);
    std::string r = "[";  // (built in steps: GCC 12 warns, wrongly, on one long "[" + ...)
    r += io::format_number(a.start - half);
    r += ':';
    r += io::format_number(a.stop + half);
    r += ']';
    return r;
  };
  const std::string grid_text = "theta_ref_deg " + schedule.grid.theta_ref_deg.text() +
                                " x payload_kg " + schedule.grid.payload_kg.text();
  p.script = "set datafile missing 'nan'\nset multiplot layout 1,2 title " +
             io::gnuplot_quote("gain schedule (" + schedule.strategy + "): " + grid_text + ", " +
                               std::to_string(schedule.feasible_count()) + " of " +
                               std::to_string(schedule.points.size()) + " points feasible" +
                               (bad.rows.empty() ? "" : " (x: not feasible)")) +
             "\nset xlabel 'theta_ref (deg)'\nset ylabel 'payload Mt (kg)'\n"
             "unset key\nset palette rgb 33,13,10\n"
             "set xrange " +
             range(schedule.grid.theta_ref_deg) + "\nset yrange " +
             range(schedule.grid.payload_kg) +
             "\n"
             "set title 'tuned Kvc (V s/m^2)'\n" +
             layer("3", "%.3g") +
             "set title 'objective on the oracle (log scale)'\nset logscale cb\n"
             "set format cb '%.0e'\n" +
             layer("4", "%.3g") + "unset multiplot\n";
  io::render_plot(p);
}

}  // namespace flextune::tune
