#include <flextune/surrogate/model.hpp>

#include <flextune/io/json_file.hpp>
#include <flextune/util/number_text.hpp>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace flextune::surrogate {

namespace {

double transform(const InputScaling& s, double x) {
  return s.log ? std::log(x + s.log_offset) : x;
}

nlohmann::json network_json(const Mlp& net) {
  return {{"layers", net.sizes()},
          {"hidden_activation", "tanh"},
          {"weights",
           std::vector<double>(net.weights.data(), net.weights.data() + net.weights.size())}};
}

const nlohmann::json& require(const nlohmann::json& j, const std::string& key,
                              const std::string& what) {
  if (!j.is_object() || !j.contains(key)) {
    throw std::invalid_argument(what + ": missing '" + key + "'");
  }
  return j.at(key);
}

std::string require_string(const nlohmann::json& j, const std::string& key,
                           const std::string& what) {
  const auto& v = require(j, key, what);
  if (!v.is_string()) throw std::invalid_argument(what + ": '" + key + "' must be a string");
  return v.get<std::string>();
}

Mlp network_from_json(const nlohmann::json& j, std::size_t inputs, const std::string& what) {
  const auto& layers = require(j, "layers", what);
  if (!layers.is_array()) throw std::invalid_argument(what + ": 'layers' must be an array");
  std::vector<int> sizes;
  for (const auto& s : layers) {
    if (!s.is_number_integer()) {
      throw std::invalid_argument(what + ": 'layers' must hold integers, got " + s.dump());
    }
    sizes.push_back(s.get<int>());
  }
  if (sizes.empty() || sizes.front() != static_cast<int>(inputs)) {
    throw std::invalid_argument(what + ": layers " + layers.dump() + " must start with the " +
                                std::to_string(inputs) + " inputs of the model");
  }
  if (require_string(j, "hidden_activation", what) != "tanh") {
    throw std::invalid_argument(what + ": hidden_activation must be 'tanh'");
  }
  Mlp net;
  try {
    net = Mlp(sizes);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(what + ": " + e.what());
  }
  const auto& w = require(j, "weights", what);
  if (!w.is_array() || static_cast<Eigen::Index>(w.size()) != net.parameter_count()) {
    throw std::invalid_argument(what + ": 'weights' must hold " +
                                std::to_string(net.parameter_count()) + " numbers for layers " +
                                layers.dump() + ", got " +
                                (w.is_array() ? std::to_string(w.size()) : w.type_name()));
  }
  for (std::size_t k = 0; k < w.size(); ++k) {
    if (!w[k].is_number() || !std::isfinite(w[k].get<double>())) {
      throw std::invalid_argument(what + ": weight " + std::to_string(k) +
                                  " is not a finite number");
    }
    net.weights[static_cast<Eigen::Index>(k)] = w[k].get<double>();
  }
  return net;
}

// The "regressors" array of `j` (a version-1 file, or one output of a version-2 file).
std::vector<Mlp> committee_from_json(const nlohmann::json& j, std::size_t inputs,
                                     const std::string& what) {
  const auto& jrs = require(j, "regressors", what);
  if (!jrs.is_array() || jrs.empty()) {
    throw std::invalid_argument(what + ": 'regressors' must be a non-empty array of networks");
  }
  std::vector<Mlp> regressors;
  for (std::size_t k = 0; k < jrs.size(); ++k) {
    const std::string member = what + ": regressor " + std::to_string(k);
    if (require_string(jrs[k], "output", member) != "linear") {
      throw std::invalid_argument(member + ": output must be 'linear'");
    }
    regressors.push_back(network_from_json(jrs[k], inputs, member));
  }
  return regressors;
}

}  // namespace

void InputScaling::validate() const {
  if (name.empty()) throw std::invalid_argument("an input has an empty name");
  if (!std::isfinite(lower) || !std::isfinite(upper) || !(lower < upper)) {
    throw std::invalid_argument("input '" + name + "' has range [" + util::number_text(lower) +
                                ", " + util::number_text(upper) +
                                "]: must be finite with lower < upper");
  }
  if (log && !(std::isfinite(log_offset) && lower + log_offset > 0)) {
    throw std::invalid_argument("input '" + name + "' log offset " + util::number_text(log_offset) +
                                ": lower + offset must be > 0");
  }
}

double OutputScaling::transform(double y) const {
  return log ? std::log(y + offset) : y;
}

double OutputScaling::inverse(double z) const {
  return log ? std::exp(z) - offset : z;
}

std::string OutputScaling::text() const {
  if (!log) return "linear";
  return offset == 0 ? std::string("log(y)") : "log(y + " + util::number_text(offset) + ")";
}

void OutputScaling::validate() const {
  if (name.empty()) throw std::invalid_argument("an output has an empty name");
  if (log && !std::isfinite(offset)) {
    throw std::invalid_argument("output '" + name + "' log offset " + util::number_text(offset) +
                                ": must be finite");
  }
  if (!(std::isfinite(mean) && std::isfinite(std) && std > 0 && min <= max)) {
    throw std::invalid_argument("output '" + name + "': invalid scaling (mean " +
                                util::number_text(mean) + ", std " + util::number_text(std) +
                                ", bounds [" + util::number_text(min) + ", " +
                                util::number_text(max) + "])");
  }
}

namespace {

std::vector<Output> criterion_only(const TargetScaling& t, std::vector<Mlp> regressors) {
  std::vector<Output> outputs(1);
  outputs[0].scaling = {"criterion", true, 0.0, t.mean_log, t.std_log, t.min_log, t.max_log};
  outputs[0].committee = std::move(regressors);
  return outputs;
}

}  // namespace

Model::Model(std::vector<InputScaling> inputs, TargetScaling target, std::vector<Mlp> regressors,
             Mlp classifier, double constant_stable_probability, nlohmann::json info)
    : Model(std::move(inputs), criterion_only(target, std::move(regressors)), std::move(classifier),
            constant_stable_probability, std::move(info)) {}

Model::Model(std::vector<InputScaling> inputs, std::vector<Output> outputs, Mlp classifier,
             double constant_stable_probability, nlohmann::json info)
    : inputs_(std::move(inputs)),
      outputs_(std::move(outputs)),
      classifier_(std::move(classifier)),
      constant_probability_(constant_stable_probability),
      info_(std::move(info)) {
  if (inputs_.empty()) throw std::invalid_argument("a model needs at least one input");
  if (inputs_.size() > static_cast<std::size_t>(kMaxLayerWidth)) {
    throw std::invalid_argument("a model has at most " + std::to_string(kMaxLayerWidth) +
                                " inputs");
  }
  for (const auto& s : inputs_) {
    s.validate();
    names_.push_back(s.name);
    lower_.push_back(s.lower);
    upper_.push_back(s.upper);
    const double z0 = transform(s, s.lower), z1 = transform(s, s.upper);
    a_.push_back(2.0 / (z1 - z0));
    b_.push_back(-1.0 - 2.0 * z0 / (z1 - z0));
  }
  if (outputs_.empty()) throw std::invalid_argument("a model needs at least one regressor");
  // predict() and predict_log() are output 0 read as log C.
  const OutputScaling& c = outputs_.front().scaling;
  if (c.name != "criterion" || !c.log || c.offset != 0) {
    throw std::invalid_argument("output 0 must be the criterion as log(y), got '" + c.name +
                                "' as " + c.text());
  }
  for (const Output& out : outputs_) {
    out.scaling.validate();
    const std::string& name = out.scaling.name;
    if (std::find(output_names_.begin(), output_names_.end(), name) != output_names_.end()) {
      throw std::invalid_argument("output '" + name + "' appears twice");
    }
    output_names_.push_back(name);
    if (out.committee.empty()) {
      throw std::invalid_argument("output '" + name + "' needs at least one regressor");
    }
    for (const Mlp& r : out.committee) {
      if (r.sizes().empty() || r.inputs() != static_cast<int>(inputs_.size())) {
        throw std::invalid_argument("each regressor must have " + std::to_string(inputs_.size()) +
                                    " inputs");
      }
      if (r.sizes() != out.committee.front().sizes()) {
        throw std::invalid_argument("the regressors of a committee must have the same layers");
      }
    }
  }
  if (!classifier_.sizes().empty() && classifier_.inputs() != static_cast<int>(inputs_.size())) {
    throw std::invalid_argument("the classifier must have " + std::to_string(inputs_.size()) +
                                " inputs");
  }
  if (!(constant_probability_ >= 0 && constant_probability_ <= 1)) {
    throw std::invalid_argument("constant stable probability " +
                                util::number_text(constant_probability_) + ": must be in [0, 1]");
  }
}

std::optional<std::size_t> Model::find_output(std::string_view name) const {
  for (std::size_t k = 0; k < output_names_.size(); ++k) {
    if (output_names_[k] == name) return k;
  }
  return std::nullopt;
}

void Model::require_trained() const {
  if (outputs_.empty()) {
    throw std::invalid_argument("surrogate model is empty (neither trained nor loaded)");
  }
}

void Model::scale_inputs(const double* x, double* u) const {
  for (std::size_t i = 0; i < inputs_.size(); ++i) {
    u[i] = a_[i] * transform(inputs_[i], x[i]) + b_[i];
  }
}

double Model::predict_transformed(std::size_t k, const double* x, double* dz_dx,
                                  Extrapolation extrapolation) const {
  require_trained();
  if (k >= outputs_.size()) {
    throw std::invalid_argument("output " + std::to_string(k) + " does not exist (the model has " +
                                std::to_string(outputs_.size()) + ")");
  }
  require_in_domain(x, extrapolation);
  const Output& out = outputs_[k];
  double u[kMaxLayerWidth];
  scale_inputs(x, u);
  double dt_du[kMaxLayerWidth];
  double t = 0;
  const std::size_t n = inputs_.size();
  if (out.committee.size() == 1) {
    t = out.committee.front().evaluate(u, dz_dx ? dt_du : nullptr);
  } else {
    // The committee's mean, and the mean of the members' gradients.
    double member_grad[kMaxLayerWidth];
    if (dz_dx) std::fill(dt_du, dt_du + n, 0.0);
    for (const Mlp& r : out.committee) {
      t += r.evaluate(u, dz_dx ? member_grad : nullptr);
      if (dz_dx) {
        for (std::size_t i = 0; i < n; ++i) dt_du[i] += member_grad[i];
      }
    }
    const double inv = 1.0 / static_cast<double>(out.committee.size());
    t *= inv;
    if (dz_dx) {
      for (std::size_t i = 0; i < n; ++i) dt_du[i] *= inv;
    }
  }
  const OutputScaling& s = out.scaling;
  const double z = s.mean + s.std * t;
  const double bounded = std::clamp(z, s.min, s.max);
  if (dz_dx) {
    const bool active = bounded != z;
    for (std::size_t i = 0; i < n; ++i) {
      const double du_dx = inputs_[i].log ? a_[i] / (x[i] + inputs_[i].log_offset) : a_[i];
      dz_dx[i] = active ? 0.0 : s.std * dt_du[i] * du_dx;
    }
  }
  return bounded;
}

double Model::predict_output(std::size_t k, const double* x, double* dy_dx,
                             Extrapolation extrapolation) const {
  const double z = predict_transformed(k, x, dy_dx, extrapolation);
  const OutputScaling& s = outputs_[k].scaling;
  if (!s.log) return z;
  const double ez = std::exp(z);
  if (dy_dx) {
    for (std::size_t i = 0; i < inputs_.size(); ++i) dy_dx[i] *= ez;
  }
  return ez - s.offset;
}

double Model::predict_log(const double* x, double* dlogC_dx, Extrapolation extrapolation) const {
  return predict_transformed(0, x, dlogC_dx, extrapolation);
}

double Model::predict(const double* x, Extrapolation extrapolation) const {
  return std::exp(predict_transformed(0, x, nullptr, extrapolation));
}

double Model::predict_with_gradient(const double* x, double* dC_dx,
                                    Extrapolation extrapolation) const {
  return predict_output(0, x, dC_dx, extrapolation);
}

double Model::stable_probability(const double* x, Extrapolation extrapolation) const {
  require_trained();
  require_in_domain(x, extrapolation);
  if (classifier_.sizes().empty()) return constant_probability_;
  double u[kMaxLayerWidth];
  scale_inputs(x, u);
  const double z = classifier_.evaluate(u, nullptr);
  return 1.0 / (1.0 + std::exp(-z));
}

bool Model::in_domain(const double* x, std::string* why) const {
  for (std::size_t i = 0; i < inputs_.size(); ++i) {
    if (!(x[i] >= lower_[i] && x[i] <= upper_[i])) {
      if (why) {
        std::string value = util::number_text(x[i]);
        // A value just beyond a bound would print as the bound itself: show all digits.
        if (value == util::number_text(lower_[i]) || value == util::number_text(upper_[i])) {
          std::ostringstream exact;
          exact.precision(17);
          exact << x[i];
          value = exact.str();
        }
        *why = names_[i] + " = " + value + " is outside the model's domain [" +
               util::number_text(lower_[i]) + ", " + util::number_text(upper_[i]) + "]";
      }
      return false;
    }
  }
  return true;
}

void Model::throw_outside_domain(const double* x) const {
  std::string why;
  in_domain(x, &why);
  throw std::invalid_argument(why);
}

nlohmann::json Model::to_json() const {
  nlohmann::json inputs = nlohmann::json::array();
  for (const auto& s : inputs_) {
    inputs.push_back({{"name", s.name},
                      {"lower", s.lower},
                      {"upper", s.upper},
                      {"scale", s.log ? "log" : "linear"},
                      {"log_offset", s.log_offset}});
  }
  nlohmann::json classifier;
  if (classifier_.sizes().empty()) {
    classifier = {{"kind", "constant"}, {"stable_probability", constant_probability_}};
  } else {
    classifier = network_json(classifier_);
    classifier["kind"] = "mlp";
    classifier["output"] = "logistic";
  }
  nlohmann::json outputs = nlohmann::json::array();
  for (const Output& out : outputs_) {
    nlohmann::json regressors = nlohmann::json::array();
    for (const Mlp& r : out.committee) {
      nlohmann::json jr = network_json(r);
      jr["output"] = "linear";
      regressors.push_back(jr);
    }
    const OutputScaling& sc = out.scaling;
    outputs.push_back({{"name", sc.name},
                       {"transform", sc.log ? "log" : "linear"},
                       {"offset", sc.offset},
                       {"mean", sc.mean},
                       {"std", sc.std},
                       {"min", sc.min},
                       {"max", sc.max},
                       {"regressors", regressors}});
  }
  nlohmann::json j = {{"format", "flextune-surrogate"},
                      {"format_version", kModelFormatVersion},
                      {"inputs", inputs},
                      {"outputs", outputs},
                      {"classifier", classifier}};
  for (const auto& [key, value] : info_.items()) j[key] = value;
  return j;
}

void Model::save(const std::filesystem::path& path) const {
  io::write_json_file(path, to_json());
}

Model Model::from_json(const nlohmann::json& j, const std::string& source) {
  if (!j.is_object()) throw std::invalid_argument(source + ": a model file holds a JSON object");
  if (require_string(j, "format", source) != "flextune-surrogate") {
    throw std::invalid_argument(source + ": not a flextune surrogate model (format '" +
                                j["format"].get<std::string>() + "')");
  }
  const auto& version = require(j, "format_version", source);
  if (!version.is_number_integer() ||
      (version.get<int>() != 1 && version.get<int>() != kModelFormatVersion)) {
    throw std::invalid_argument(source + ": model format_version " + version.dump() +
                                " is not supported (this flextune reads versions 1 and " +
                                std::to_string(kModelFormatVersion) + ")");
  }
  const auto& jin = require(j, "inputs", source);
  if (!jin.is_array() || jin.empty()) {
    throw std::invalid_argument(source + ": 'inputs' must be a non-empty array");
  }
  std::vector<InputScaling> inputs;
  for (std::size_t i = 0; i < jin.size(); ++i) {
    const std::string what = source + ": input " + std::to_string(i);
    InputScaling s;
    s.name = require_string(jin[i], "name", what);
    s.lower = io::require_number(jin[i], "lower", what);
    s.upper = io::require_number(jin[i], "upper", what);
    const std::string scale = require_string(jin[i], "scale", what);
    if (scale != "log" && scale != "linear") {
      throw std::invalid_argument(what + ": scale '" + scale + "' (expected linear or log)");
    }
    s.log = scale == "log";
    s.log_offset = io::require_number(jin[i], "log_offset", what);
    try {
      s.validate();
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(source + ": " + e.what());
    }
    inputs.push_back(s);
  }
  std::vector<Output> outputs;
  if (version.get<int>() == 1) {
    // Version 1: the criterion alone, as "target" (log C) and "regressors".
    const std::string twhat = source + ": target";
    const auto& jt = require(j, "target", source);
    if (require_string(jt, "transform", twhat) != "log") {
      throw std::invalid_argument(twhat + ": transform must be 'log'");
    }
    TargetScaling target;
    target.mean_log = io::require_number(jt, "mean_log", twhat);
    target.std_log = io::require_number(jt, "std_log", twhat);
    target.min_log = io::require_number(jt, "min_log", twhat);
    target.max_log = io::require_number(jt, "max_log", twhat);
    outputs = criterion_only(target, committee_from_json(j, inputs.size(), source));
  } else {
    const auto& jouts = require(j, "outputs", source);
    if (!jouts.is_array() || jouts.empty()) {
      throw std::invalid_argument(source + ": 'outputs' must be a non-empty array");
    }
    for (std::size_t k = 0; k < jouts.size(); ++k) {
      const std::string what = source + ": output " + std::to_string(k);
      Output out;
      OutputScaling& sc = out.scaling;
      sc.name = require_string(jouts[k], "name", what);
      const std::string named = what + " ('" + sc.name + "')";
      const std::string transform = require_string(jouts[k], "transform", named);
      if (transform != "log" && transform != "linear") {
        throw std::invalid_argument(named + ": transform '" + transform +
                                    "' (expected log or linear)");
      }
      sc.log = transform == "log";
      sc.offset = io::require_number(jouts[k], "offset", named);
      sc.mean = io::require_number(jouts[k], "mean", named);
      sc.std = io::require_number(jouts[k], "std", named);
      sc.min = io::require_number(jouts[k], "min", named);
      sc.max = io::require_number(jouts[k], "max", named);
      out.committee = committee_from_json(jouts[k], inputs.size(), named);
      outputs.push_back(std::move(out));
    }
  }
  const auto& jc = require(j, "classifier", source);
  const std::string kind = require_string(jc, "kind", source + ": classifier");
  Mlp classifier;
  double constant = 1.0;
  if (kind == "mlp") {
    if (require_string(jc, "output", source + ": classifier") != "logistic") {
      throw std::invalid_argument(source + ": classifier output must be 'logistic'");
    }
    classifier = network_from_json(jc, inputs.size(), source + ": classifier");
  } else if (kind == "constant") {
    constant = io::require_number(jc, "stable_probability", source + ": classifier");
  } else {
    throw std::invalid_argument(source + ": classifier kind '" + kind +
                                "' (expected mlp or constant)");
  }
  nlohmann::json info = nlohmann::json::object();
  for (const char* key : {"trainer", "metrics", "provenance"}) {
    if (!require(j, key, source).is_object()) {
      throw std::invalid_argument(source + ": '" + key + "' must be a JSON object");
    }
    info[key] = j[key];
  }
  if (j.contains("flextune_version")) info["flextune_version"] = j["flextune_version"];
  // The default surrogate's recipe: compared with the wanted one when read from the cache.
  if (j.contains("recipe")) info["recipe"] = j["recipe"];
  // A distilled network's teacher and synthetic design (surrogate/distill.hpp).
  if (j.contains("distillation")) {
    if (!j["distillation"].is_object()) {
      throw std::invalid_argument(source + ": 'distillation' must be a JSON object");
    }
    info["distillation"] = j["distillation"];
  }
  try {
    Model model(std::move(inputs), std::move(outputs), std::move(classifier), constant,
                std::move(info));
    model.source_ = source;
    return model;
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(source + ": " + e.what());
  }
}

Model Model::load(const std::filesystem::path& path) {
  nlohmann::json j;
  try {
    j = io::read_json_file(path);
  } catch (const std::runtime_error& e) {
    throw std::invalid_argument(e.what());
  }
  return from_json(j, path.string());
}

}  // namespace flextune::surrogate
