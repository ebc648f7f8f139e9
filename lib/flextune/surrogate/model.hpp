// A trained surrogate: input scalers, one or more outputs (each its own committee of
// regressor networks and its own target transform), the feasibility classifier, the domain
// it is valid on, and its provenance; saved as JSON.
//
// Output 0 is always "criterion" (log C); the others are metric columns of the data set
// (settling_time_s, overshoot_percent, ..., see sim/metric.hpp), each in its own unit.
//
// Prediction path of output k (all const, allocation-free, thread-safe):
//   x (physical units) → u_i = a_i·T_i(x_i) + b_i ∈ [−1, 1], T_i = x or log(x + offset_i)
//   → t = mean over output k's committee of regressor_j(u)
//   → z = mean_k + std_k·t, bounded to [min_k, max_k] (the training range of z)
//   → y = exp(z) − offset_k (a log output) or y = z (a linear one).
//   Feasibility: p = sigmoid(classifier(u)), stable when p ≥ 0.5.
// Stack buffers of kMaxLayerWidth hold u and the gradients, so a model has at most that
// many inputs (the constructor refuses more).
//
// One domain rule: every prediction refuses an x outside the domain the model was trained
// on (std::invalid_argument naming the variable, its value and the range), unless the
// caller asks for extrapolation explicitly. The check is exact (a point one ulp beyond a
// bound is outside), so callers keep their points inside the bounds themselves.
//
// File format 2 holds the outputs; format 1 (one criterion output, "target" and
// "regressors") is still read.
#pragma once

#include <flextune/surrogate/mlp.hpp>

#include <nlohmann/json.hpp>

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace flextune::surrogate {

/// The model file format this build writes; it reads this one and version 1.
inline constexpr int kModelFormatVersion = 2;

/// How one input is mapped onto [−1, 1].
struct InputScaling {
  std::string name;
  double lower = 0, upper = 1;  ///< the domain, physical units
  bool log = false;             ///< scale log(x + log_offset) instead of x
  double log_offset = 0;        ///< > −lower when log
  /// Throws std::invalid_argument naming the input when the range or offset is invalid.
  void validate() const;
};

/// The criterion's transform, for a model with only that output: log C, standardised, and
/// bounded to the training range.
struct TargetScaling {
  double mean_log = 0;                       ///< of log C over the stable training patterns
  double std_log = 1;                        ///< > 0
  double min_log = -1e300, max_log = 1e300;  ///< predictions of log C are clamped here
};

/// One output's transform: z = log(y + offset) (log) or z = y (linear); the networks learn
/// t = (z − mean) / std, and predictions of z are clamped to [min, max].
struct OutputScaling {
  std::string name;  ///< "criterion" for output 0, else a metric column's name
  bool log = true;
  double offset = 0;                 ///< log only: finite; y + offset > 0 wherever y is fitted
  double mean = 0;                   ///< of z over the fitted patterns
  double std = 1;                    ///< > 0
  double min = -1e300, max = 1e300;  ///< bounds of z

  /// z of y (NaN where the log is undefined), and y of z.
  double transform(double y) const;
  double inverse(double z) const;
  /// "log(y + 0.5)", "log(y)" or "linear", for reports.
  std::string text() const;
  /// Throws std::invalid_argument naming the output when a value is invalid.
  void validate() const;
};

/// An output: its transform and its committee (usually several networks, all with the
/// same layer sizes, averaged in t).
struct Output {
  OutputScaling scaling;
  std::vector<Mlp> committee;
};

/// Whether a prediction outside the model's domain is refused (the default) or made.
enum class Extrapolation { refuse, allow };

class Model {
 public:
  Model() = default;
  /// Assembles a model with several outputs; outputs[0] must be the criterion (named
  /// "criterion", log with offset 0), names unique. Validates sizes (std::invalid_argument).
  Model(std::vector<InputScaling> inputs, std::vector<Output> outputs, Mlp classifier,
        double constant_stable_probability, nlohmann::json info);
  /// A model of the criterion alone (log C with the committee `regressors`).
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

  /// Output names; output 0 is "criterion" (the data set's criterion column), the others are metric
  /// columns.
  const std::vector<std::string>& output_names() const { return output_names_; }
  std::optional<std::size_t> find_output(std::string_view name) const;
  /// Output k in its own unit (e.g. s, %, V), and when dy_dx != nullptr dy/dx_i in physical units.
  /// The gradient is zero where the output's bound is active; k ≥ output_names().size() throws
  /// std::invalid_argument.
  double predict_output(std::size_t k, const double* x, double* dy_dx = nullptr,
                        Extrapolation extrapolation = Extrapolation::refuse) const;

  /// Output k on the scale its networks are fitted on, z = log(y + offset) or z = y (bounded),
  /// and dz/dx_i when dz_dx is not null.
  double predict_transformed(std::size_t k, const double* x, double* dz_dx = nullptr,
                             Extrapolation extrapolation = Extrapolation::refuse) const;

  /// Criterion C (output 0) for x in physical units (input_names() order).
  double predict(const double* x, Extrapolation extrapolation = Extrapolation::refuse) const;
  /// Also dC/dx_i in physical units (zero where the output bound is active).
  double predict_with_gradient(const double* x, double* dC_dx,
                               Extrapolation extrapolation = Extrapolation::refuse) const;
  /// log C (bounded), and optionally d log C / dx_i.
  double predict_log(const double* x, double* dlogC_dx = nullptr,
                     Extrapolation extrapolation = Extrapolation::refuse) const;
  /// Probability that x is stable, in [0, 1]; stable if ≥ 0.5.
  double stable_probability(const double* x,
                            Extrapolation extrapolation = Extrapolation::refuse) const;
  /// True inside the domain (bounds included; NaN is outside); otherwise `why` names the
  /// variable, its value and range.
  bool in_domain(const double* x, std::string* why) const;

  const std::vector<InputScaling>& input_scaling() const { return inputs_; }
  const std::vector<Output>& outputs() const { return outputs_; }
  /// The criterion's committee (usually several networks); all have the same layer sizes.
  const std::vector<Mlp>& regressors() const { return outputs_.front().committee; }
  const Mlp& regressor() const { return regressors().front(); }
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
  void require_trained() const;

  std::vector<InputScaling> inputs_;
  std::vector<std::string> names_;
  std::vector<double> lower_, upper_;
  std::vector<double> a_, b_;  ///< u = a·T(x) + b
  std::vector<Output> outputs_;
  std::vector<std::string> output_names_;
  Mlp classifier_;
  double constant_probability_ = 1.0;
  nlohmann::json info_ = nlohmann::json::object();
  std::string source_;
};

}  // namespace flextune::surrogate
