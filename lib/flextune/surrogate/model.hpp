// A trained surrogate: input scalers, the regressor network(s) for log C, the feasibility
// classifier, the domain it is valid on, and its provenance; saved as JSON.
//
// Prediction path (all const, allocation-free, thread-safe):
//   x (physical units) → u_i = a_i·T_i(x_i) + b_i ∈ [−1, 1], T_i = x or log(x + offset_i)
//   → t = mean over the committee of regressor_k(u) (one network unless trained as a
//     committee) → log C = mean + std·t, bounded to the training range of log C
//   → C = exp(log C).
//   Feasibility: p = sigmoid(classifier(u)), stable when p ≥ 0.5.
//
// One domain rule: every prediction refuses an x outside the domain the model was trained
// on (std::invalid_argument naming the variable, its value and the range), unless the
// caller asks for extrapolation explicitly. The check is exact (a point one ulp beyond a
// bound is outside), so callers keep their points inside the bounds themselves.
#pragma once

#include <flextune/surrogate/mlp.hpp>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace flextune::surrogate {

/// The model file format this build writes and reads.
inline constexpr int kModelFormatVersion = 1;

/// How one input is mapped onto [−1, 1].
struct InputScaling {
  std::string name;
  double lower = 0, upper = 1;  ///< the domain, physical units
  bool log = false;             ///< scale log(x + log_offset) instead of x
  double log_offset = 0;        ///< > −lower when log
  /// Throws std::invalid_argument naming the input when the range or offset is invalid.
  void validate() const;
};

/// The target transform: log C, standardised, and bounded to the training range.
struct TargetScaling {
  double mean_log = 0;                       ///< of log C over the stable training patterns
  double std_log = 1;                        ///< > 0
  double min_log = -1e300, max_log = 1e300;  ///< predictions of log C are clamped here
};

/// Whether a prediction outside the model's domain is refused (the default) or made.
enum class Extrapolation { refuse, allow };

class Model {
 public:
  Model() = default;
  /// Assembles a model; validates sizes (std::invalid_argument).
  Model(std::vector<InputScaling> inputs, TargetScaling target, std::vector<Mlp> regressors,
        Mlp classifier, double constant_stable_probability, nlohmann::json info);

  static Model load(const std::filesystem::path& path);  ///< throws std::invalid_argument
  void save(const std::filesystem::path& path) const;    ///< atomic
  nlohmann::json to_json() const;
  /// Checks everything (format, version, sizes, finiteness); `source` names it in errors.
  static Model from_json(const nlohmann::json& j, const std::string& source);

  const std::vector<std::string>& input_names() const { return names_; }
  const std::vector<double>& input_lower() const { return lower_; }
  const std::vector<double>& input_upper() const { return upper_; }
  std::size_t input_count() const { return names_.size(); }

  // Each prediction throws std::invalid_argument (in_domain's message) when x lies
  // outside the domain, unless `extrapolation` is allow.

  /// Criterion C for x in physical units (input_names() order).
  double predict(const double* x, Extrapolation extrapolation = Extrapolation::refuse) const;
  /// Also dC/dx_i in physical units (zero where the output bound is active).
  double predict_with_gradient(const double* x, double* dC_dx,
                               Extrapolation extrapolation = Extrapolation::refuse) const;
  /// log C (bounded), and optionally d log C / dx_i.
  double predict_log(const double* x, double* dlogC_dx = nullptr,
                     Extrapolation extrapolation = Extrapolation::refuse) const;
  /// Output names; output 0 is "criterion" (the data set's criterion column).
  const std::vector<std::string>& output_names() const;
  std::optional<std::size_t> find_output(std::string_view name) const;
  /// Output k in its own unit, and when dy_dx != nullptr dy/dx_i in physical units.
  double predict_output(std::size_t k, const double* x, double* dy_dx = nullptr,
                        Extrapolation extrapolation = Extrapolation::refuse) const;
  /// Probability that x is stable, in [0, 1]; stable if ≥ 0.5.
  double stable_probability(const double* x,
                            Extrapolation extrapolation = Extrapolation::refuse) const;
  /// True inside the domain (bounds included; NaN is outside); otherwise `why` names the
  /// variable, its value and range.
  bool in_domain(const double* x, std::string* why) const;

  const std::vector<InputScaling>& input_scaling() const { return inputs_; }
  const TargetScaling& target_scaling() const { return target_; }
  /// The committee (usually one network); all have the same layer sizes.
  const std::vector<Mlp>& regressors() const { return regressors_; }
  const Mlp& regressor() const { return regressors_.front(); }
  /// Empty (no layers) when the classifier is a constant (no unstable training pattern).
  const Mlp& classifier() const { return classifier_; }
  /// Trainer, metrics, provenance (and a default surrogate's recipe) as stored in the file.
  const nlohmann::json& info() const { return info_; }
  nlohmann::json& info() { return info_; }
  /// Where the model was loaded from (from_json's `source`); empty for a model made here.
  const std::string& source() const { return source_; }

  /// Scales x into u (input_count() values).
  void scale_inputs(const double* x, double* u) const;

 private:
  // Throws in_domain's message when x is outside; no allocation unless it throws.
  void require_in_domain(const double* x, Extrapolation extrapolation) const {
    if (extrapolation == Extrapolation::allow) return;
    for (std::size_t i = 0; i < lower_.size(); ++i) {
      if (!(x[i] >= lower_[i] && x[i] <= upper_[i])) [[unlikely]] {
        throw_outside_domain(x);
      }
    }
  }
  [[noreturn]] void throw_outside_domain(const double* x) const;

  std::vector<InputScaling> inputs_;
  std::vector<std::string> names_;
  std::vector<double> lower_, upper_;
  std::vector<double> a_, b_;  ///< u = a·T(x) + b
  TargetScaling target_;
  std::vector<Mlp> regressors_;
  Mlp classifier_;
  double constant_probability_ = 1.0;
  nlohmann::json info_ = nlohmann::json::object();
  std::string source_;
};

}  // namespace flextune::surrogate
