#include <flextune/surrogate/train.hpp>

#include <flextune/data/design.hpp>
#include <flextune/surrogate/lm.hpp>
#include <flextune/surrogate/metrics.hpp>
#include <flextune/surrogate/scg.hpp>
#include <flextune/util/fnv1a.hpp>
#include <flextune/util/number_text.hpp>
#include <flextune/util/parallel_for.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace flextune::surrogate {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

std::string sizes_text(const std::vector<int>& v) {
  std::string s;
  for (int x : v) {
    if (!s.empty()) s += '-';
    s += std::to_string(x);
  }
  return s;
}

// splitmix64: decorrelates the per-restart seeds derived from one user seed.
unsigned long long mix(unsigned long long x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

// The patterns one committee member learns from: fitting (U, t) and early stopping
// (Uv, tv); c / cv flag censored targets (unstable patterns: log C at least t).
struct MemberData {
  Eigen::MatrixXd U, Uv;
  Eigen::VectorXd t, tv;
  Eigen::ArrayXd c, cv;
};

struct RestartResult {
  Eigen::VectorXd weights;
  double selection_error = std::numeric_limits<double>::infinity();
  int iterations = 0;
  std::string termination;
};

RestartResult fit_regressor(const std::vector<int>& sizes, unsigned long long seed,
                            const TrainOptions& o, const MemberData& md) {
  const Eigen::MatrixXd &U = md.U, &Uv = md.Uv;
  const Eigen::VectorXd &t = md.t, &tv = md.tv;
  Mlp net(sizes);
  net.initialise(seed);
  RestartResult result;
  const bool early = Uv.cols() > 0;
  if (o.trainer == Trainer::lm) {
    LmOptions lo;
    lo.max_iterations = std::min(o.max_iterations, 1000);
    lo.patience = o.lm_patience;
    const LmSummary s = lm_fit(net, U, t, md.c, Uv, tv, md.cv, lo);
    result.iterations = s.iterations;
    result.termination = s.termination;
  } else {
    ScgOptions so;
    so.max_iterations = o.max_iterations;
    so.gradient_tolerance = o.gradient_tolerance;
    Mlp::Cache cache;
    const ValueAndGradient f = [&](const Eigen::VectorXd& w, Eigen::VectorXd& grad) {
      net.weights = w;
      net.forward(U, cache);
      const Eigen::RowVectorXd residual = residuals(cache.a.back(), t, md.c);
      net.backward(cache, residual, grad);
      if (o.weight_decay > 0) {
        grad += o.weight_decay * w;
        return 0.5 * residual.squaredNorm() + 0.5 * o.weight_decay * w.squaredNorm();
      }
      return 0.5 * residual.squaredNorm();
    };
    double best = std::numeric_limits<double>::infinity();
    Eigen::VectorXd best_w = net.weights;
    int since_best = 0;
    Mlp probe = net;
    const ScgCallback callback = [&](int, const Eigen::VectorXd& w, double) {
      if (!early) return true;
      probe.weights = w;
      const double e = half_squared_residuals(probe, Uv, tv, md.cv);
      if (e < best) {
        best = e;
        best_w = w;
        since_best = 0;
      } else if (++since_best >= o.patience) {
        return false;
      }
      return true;
    };
    Eigen::VectorXd w = net.weights;
    if (early) {
      probe.weights = w;
      best = half_squared_residuals(probe, Uv, tv, md.cv);
    }
    const ScgSummary s = scg_minimize(f, w, so, callback);
    net.weights = early ? best_w : w;
    result.iterations = s.iterations;
    result.termination = early && s.termination == ScgTermination::stopped_by_callback
                             ? "validation early stop"
                             : to_string(s.termination);
  }
  result.weights = net.weights;
  result.selection_error =
      early ? half_squared_residuals(net, Uv, tv, md.cv) : half_squared_residuals(net, U, t, md.c);
  if (!std::isfinite(result.selection_error)) {
    result.selection_error = std::numeric_limits<double>::infinity();
  }
  return result;
}

// Weighted cross-entropy of a logistic output plus ½α|w|², minimised by SCG.
RestartResult fit_classifier(const std::vector<int>& sizes, unsigned long long seed,
                             const TrainOptions& o, const Eigen::MatrixXd& U,
                             const Eigen::VectorXd& y, const Eigen::VectorXd& class_weight) {
  Mlp net(sizes);
  net.initialise(seed);
  Mlp::Cache cache;
  const double alpha = o.classifier_weight_decay;
  const ValueAndGradient f = [&](const Eigen::VectorXd& w, Eigen::VectorXd& grad) {
    net.weights = w;
    net.forward(U, cache);
    const Eigen::RowVectorXd& z = cache.a.back();
    Eigen::RowVectorXd delta(z.size());
    double e = 0;
    for (Eigen::Index n = 0; n < z.size(); ++n) {
      // softplus(z) − y z, written to stay finite for large |z|.
      const double zn = z[n];
      const double softplus = zn > 0 ? zn + std::log1p(std::exp(-zn)) : std::log1p(std::exp(zn));
      e += class_weight[n] * (softplus - y[n] * zn);
      const double p = 1.0 / (1.0 + std::exp(-zn));
      delta[n] = class_weight[n] * (p - y[n]);
    }
    net.backward(cache, delta, grad);
    grad += alpha * w;
    return e + 0.5 * alpha * w.squaredNorm();
  };
  ScgOptions so;
  // The iteration cap of the options bounds every fit, the classifier's too (each of its
  // iterations costs as much as the regressor's: both pass over all patterns).
  so.max_iterations = std::min(o.classifier_max_iterations, o.max_iterations);
  so.gradient_tolerance = 1e-8;
  Eigen::VectorXd w = net.weights;
  const ScgSummary s = scg_minimize(f, w, so);
  RestartResult r;
  r.weights = w;
  r.selection_error =
      std::isfinite(s.final_value) ? s.final_value : std::numeric_limits<double>::infinity();
  r.iterations = s.iterations;
  r.termination = to_string(s.termination);
  return r;
}

}  // namespace

// The choice and its figures: train.hpp, above the declaration.
std::map<std::string, OutputFit> default_output_fits() {
  return {{"integral_delta_sq", {true, 0.0, false}}, {"integral_t_delta_sq", {true, 0.0, false}},
          {"ise_error", {true, 0.0, false}},         {"itae_error", {true, 0.0, false}},
          {"settling_time_s", {true, 0.0, true}},    {"overshoot_percent", {true, 1.0, true}},
          {"rise_time_s", {true, 0.0, false}},       {"peak_abs_command_V", {true, 0.0, true}},
          {"final_error_deg", {true, 1e-4, true}},   {"peak_tip_deflection_m", {true, 0.0, false}}};
}

std::string_view trainer_name(Trainer trainer) {
  return trainer == Trainer::lm ? "lm" : "scg";
}

std::vector<std::string> trainer_names() {
  return {"scg", "lm"};
}

Trainer parse_trainer(std::string_view name) {
  if (name == "scg") return Trainer::scg;
  if (name == "lm") return Trainer::lm;
  throw std::invalid_argument("unknown trainer '" + std::string(name) + "' (expected scg or lm)");
}

void TrainOptions::validate() const {
  std::ostringstream out;
  out.precision(10);
  if (hidden.empty()) {
    out << "hidden: at least one hidden layer is needed";
  } else if (std::any_of(hidden.begin(), hidden.end(),
                         [](int h) { return h < 1 || h > kMaxLayerWidth; })) {
    out << "hidden = " << sizes_text(hidden) << ": each size must be in 1.." << kMaxLayerWidth;
  } else if (hidden.size() > 6) {
    out << "hidden = " << sizes_text(hidden) << ": at most 6 hidden layers";
  } else if (trainer != Trainer::scg && trainer != Trainer::lm) {
    out << "trainer = " << static_cast<int>(trainer) << ": must be scg or lm";
  } else if (committee < 1 || committee > 50) {
    out << "committee = " << committee << ": must be in 1..50";
  } else if (restarts < 1 || restarts > 1000) {
    out << "restarts = " << restarts << ": must be in 1..1000";
  } else if (!(test_fraction >= 0 && test_fraction <= 0.9)) {
    out << "test_fraction = " << test_fraction << ": must be in [0, 0.9]";
  } else if (!(validation_fraction >= 0 && validation_fraction <= 0.5)) {
    out << "validation_fraction = " << validation_fraction << ": must be in [0, 0.5]";
  } else if (max_iterations < 1 || max_iterations > kMaxIterations) {
    out << "max_iterations = " << max_iterations << ": must be in 1.." << kMaxIterations;
  } else if (patience < 1) {
    out << "patience = " << patience << ": must be >= 1";
  } else if (lm_patience < 1) {
    out << "lm_patience = " << lm_patience << ": must be >= 1";
  } else if (!(gradient_tolerance >= 0 && std::isfinite(gradient_tolerance))) {
    out << "gradient_tolerance = " << gradient_tolerance << ": must be finite and >= 0";
  } else if (!(weight_decay >= 0 && std::isfinite(weight_decay))) {
    out << "weight_decay = " << weight_decay << ": must be finite and >= 0";
  } else if (weight_decay > 0 && trainer == Trainer::lm) {
    out << "weight_decay = " << weight_decay << ": only the scg trainer applies it";
  } else if (!(output_bound_margin >= 0)) {
    out << "output_bound_margin = " << output_bound_margin << ": must be >= 0";
  } else if (classifier_hidden.empty() ||
             std::any_of(classifier_hidden.begin(), classifier_hidden.end(),
                         [](int h) { return h < 1 || h > kMaxLayerWidth; }) ||
             classifier_hidden.size() > 6) {
    out << "classifier_hidden = " << sizes_text(classifier_hidden) << ": 1..6 layers of 1.."
        << kMaxLayerWidth;
  } else if (classifier_restarts < 1 || classifier_restarts > 1000) {
    out << "classifier_restarts = " << classifier_restarts << ": must be in 1..1000";
  } else if (!(classifier_weight_decay >= 0 && std::isfinite(classifier_weight_decay))) {
    // An infinite decay makes the objective infinite at any non-zero weight: the fit
    // stops at once and saves an untrained classifier.
    out << "classifier_weight_decay = " << classifier_weight_decay << ": must be finite and >= 0";
  } else if (classifier_max_iterations < 1 || classifier_max_iterations > kMaxIterations) {
    out << "classifier_max_iterations = " << classifier_max_iterations << ": must be in 1.."
        << kMaxIterations;
  } else if (max_patterns < 1) {
    out << "max_patterns = 0: must be >= 1";
  } else {
    for (const auto& [name, offset] : log_offsets) {
      if (!std::isfinite(offset)) {
        out << "log_offsets[" << name << "] = " << offset << ": must be finite";
        break;
      }
    }
  }
  for (std::size_t k = 0; k < outputs.size() && out.str().empty(); ++k) {
    if (outputs[k].empty()) {
      out << "outputs: an empty name";
    } else if (outputs[k] == "criterion") {
      out << "outputs = 'criterion': the criterion is output 0 already";
    } else if (std::find(outputs.begin(), outputs.begin() + static_cast<std::ptrdiff_t>(k),
                         outputs[k]) != outputs.begin() + static_cast<std::ptrdiff_t>(k)) {
      out << "outputs: '" << outputs[k] << "' appears twice";
    }
  }
  for (const auto& [name, fit] : output_fits) {
    if (!out.str().empty()) break;
    if (fit.log && !std::isfinite(fit.offset)) {
      out << "output_fits[" << name << "].offset = " << fit.offset << ": must be finite";
    }
  }
  if (!out.str().empty()) throw std::invalid_argument("invalid training option " + out.str());
}

nlohmann::json to_json(const FitMetrics& m) {
  return {{"patterns", m.count},
          {"nmse", m.nmse},
          {"r", m.r},
          {"nmse_log", m.nmse_log},
          {"r_log", m.r_log}};
}

nlohmann::json to_json(const ClassMetrics& m) {
  return {{"stable", m.stable},
          {"stable_flagged_unstable", m.stable_flagged},
          {"unstable", m.unstable},
          {"unstable_flagged_unstable", m.unstable_flagged}};
}

namespace {

std::vector<std::size_t> all_rows(const data::Dataset& d, const std::vector<std::size_t>& rows) {
  if (!rows.empty()) return rows;
  std::vector<std::size_t> r(d.size());
  std::iota(r.begin(), r.end(), std::size_t{0});
  return r;
}

void check_domain(const Model& model, const data::Dataset& d, std::size_t row) {
  std::string why;
  if (!model.in_domain(d.inputs[row].data(), &why)) {
    throw std::invalid_argument(d.source + ": row " + std::to_string(row + 1) + ": " + why);
  }
}

void check_names(const Model& model, const data::Dataset& d) {
  if (d.domain.names() != model.input_names()) {
    throw std::invalid_argument(d.source + ": the data set's inputs do not match the model's");
  }
}

// Metrics that cannot be formed (fewer than two patterns, a constant series) are NaN.
template <class F>
double metric_or_nan(F f) {
  try {
    return f();
  } catch (const std::invalid_argument&) {
    return std::numeric_limits<double>::quiet_NaN();
  }
}

// The values an output is fitted to, one per row of the data set: the criterion column
// for output 0, else the metric column of its name.
const std::vector<double>& target_column(const data::Dataset& d, const std::string& name) {
  if (name == "criterion") return d.criterion;
  const std::vector<double>* column = d.metric_column(name);
  if (column == nullptr) {
    std::string have;
    for (const auto& m : d.metric_names) have += (have.empty() ? "" : ", ") + m;
    throw std::invalid_argument(
        (d.source.empty() ? std::string("data set") : d.source) + ": output '" + name +
        "' is not a metric column (" +
        (have.empty() ? std::string("it has no metric columns: flextune dataset --metrics records "
                                    "them")
                      : "its metric columns: " + have) +
        ")");
  }
  if (column->size() != d.size()) {
    throw std::invalid_argument("data set columns have different lengths");
  }
  return *column;
}

// z of a value: the criterion as before (log C, C = 0 read as the smallest double), the
// others by their transform.
double transformed(const OutputScaling& s, double y) {
  if (s.name == "criterion") return std::log(std::max(y, std::numeric_limits<double>::min()));
  return s.transform(y);
}

}  // namespace

void check_outputs(const data::Dataset& d, const std::vector<std::string>& outputs) {
  for (const std::string& name : outputs) (void)target_column(d, name);
}

FitMetrics evaluate_fit(const Model& model, const data::Dataset& d,
                        const std::vector<std::size_t>& rows_in, std::size_t output) {
  check_names(model, d);
  if (output >= model.outputs().size()) {
    throw std::invalid_argument("evaluate_fit: the model has no output " + std::to_string(output));
  }
  const OutputScaling& s = model.outputs()[output].scaling;
  const std::vector<double>& column = target_column(d, s.name);
  std::vector<double> y, y_hat, z, z_hat;
  for (std::size_t row : all_rows(d, rows_in)) {
    if (!d.stable[row] || !std::isfinite(column[row])) continue;
    check_domain(model, d, row);
    const double zh = model.predict_transformed(output, d.inputs[row].data());
    y.push_back(column[row]);
    y_hat.push_back(s.inverse(zh));
    z.push_back(transformed(s, column[row]));
    z_hat.push_back(zh);
  }
  return fit_metrics(y, y_hat, z, z_hat);
}

FitMetrics fit_metrics(const std::vector<double>& y, const std::vector<double>& y_hat,
                       const std::vector<double>& z, const std::vector<double>& z_hat) {
  FitMetrics m;
  m.count = y.size();
  m.nmse = metric_or_nan([&] { return nmse(y, y_hat); });
  m.r = metric_or_nan([&] { return pearson_r(y, y_hat); });
  m.nmse_log = metric_or_nan([&] { return nmse(z, z_hat); });
  m.r_log = metric_or_nan([&] { return pearson_r(z, z_hat); });
  return m;
}

ClassMetrics evaluate_classifier(const Model& model, const data::Dataset& d,
                                 const std::vector<std::size_t>& rows_in) {
  check_names(model, d);
  ClassMetrics m;
  for (std::size_t row : all_rows(d, rows_in)) {
    check_domain(model, d, row);
    const bool flagged = model.stable_probability(d.inputs[row].data()) < 0.5;
    if (d.stable[row]) {
      ++m.stable;
      m.stable_flagged += flagged ? 1 : 0;
    } else {
      ++m.unstable;
      m.unstable_flagged += flagged ? 1 : 0;
    }
  }
  return m;
}

TrainSummary train(const data::Dataset& all, const TrainOptions& o) {
  const auto t_start = Clock::now();
  // A failed evaluation (its wall-clock limit) is neither a value nor a censored one.
  const data::Dataset d = data::without_failed(all);
  if (d.size() == 0) {
    throw std::invalid_argument((all.source.empty() ? std::string("data set") : all.source) +
                                ": every row is a failed evaluation; nothing to train on");
  }
  o.validate();
  d.domain.validate();
  const std::size_t N = d.size();
  if (N > o.max_patterns) {
    throw std::invalid_argument(
        (d.source.empty() ? std::string("data set") : d.source) + ": " + std::to_string(N) +
        " patterns, more than max_patterns = " + std::to_string(o.max_patterns) +
        " (training time grows with patterns x iterations x committee x restarts; train on a "
        "subsample, or raise the cap)");
  }
  const std::size_t dims = d.domain.size();
  if (d.criterion.size() != N || d.stable.size() != N) {
    throw std::invalid_argument("data set columns have different lengths");
  }
  // The outputs: the criterion, then each metric column asked for, with its fit.
  struct Target {
    std::string name;
    const std::vector<double>* values;
    OutputFit fit;
  };
  std::vector<Target> targets = {{"criterion", &d.criterion, {true, 0.0, o.censored_unstable}}};
  for (const std::string& name : o.outputs) {
    const auto it = o.output_fits.find(name);
    targets.push_back({name, &target_column(d, name),
                       it != o.output_fits.end() ? it->second : OutputFit{false, 0.0, true}});
  }

  // Split: one seeded permutation; the test rows first, then validation, then fitting.
  data::Rng rng(mix(o.seed));
  std::vector<std::size_t> perm(N);
  std::iota(perm.begin(), perm.end(), std::size_t{0});
  for (std::size_t i = N; i-- > 1;) std::swap(perm[i], perm[rng.below(i + 1)]);
  const std::size_t n_test = static_cast<std::size_t>(std::llround(o.test_fraction * N));
  const std::size_t n_val =
      o.committee > 1
          ? 0
          : static_cast<std::size_t>(std::llround(o.validation_fraction * (N - n_test)));
  std::vector<std::size_t> test_rows(perm.begin(), perm.begin() + n_test);
  std::vector<std::size_t> val_rows(perm.begin() + n_test, perm.begin() + n_test + n_val);
  std::vector<std::size_t> fit_rows(perm.begin() + n_test + n_val, perm.end());
  std::sort(test_rows.begin(), test_rows.end());
  std::sort(val_rows.begin(), val_rows.end());
  std::sort(fit_rows.begin(), fit_rows.end());
  // Members: (fitting rows, early-stopping rows). One member uses the split above; a
  // committee cuts the non-test rows (in permuted order) into folds.
  std::vector<std::pair<std::vector<std::size_t>, std::vector<std::size_t>>> members;
  if (o.committee == 1) {
    members.emplace_back(fit_rows, val_rows);
  } else {
    const std::vector<std::size_t> pool(perm.begin() + n_test, perm.end());
    for (int m = 0; m < o.committee; ++m) {
      std::vector<std::size_t> f, v;
      for (std::size_t k = 0; k < pool.size(); ++k) {
        (static_cast<int>(k % static_cast<std::size_t>(o.committee)) == m ? v : f)
            .push_back(pool[k]);
      }
      std::sort(f.begin(), f.end());
      std::sort(v.begin(), v.end());
      members.emplace_back(std::move(f), std::move(v));
    }
  }

  // Scalers.
  std::vector<InputScaling> scaling;
  for (const auto& v : d.domain.variables) {
    InputScaling s{v.name, v.lower, v.upper, false, 0.0};
    if (auto it = o.log_offsets.find(v.name); it != o.log_offsets.end()) {
      s.log = true;
      s.log_offset = it->second;
    }
    s.validate();
    scaling.push_back(s);
  }
  // Each output's transform, standardised over its exact fitting targets (stable rows
  // with a finite value), and bounded to their range widened by the margin.
  const std::size_t min_patterns = 5;
  std::vector<OutputScaling> output_scaling;
  for (const Target& t : targets) {
    OutputScaling sc{t.name, t.fit.log, t.fit.log ? t.fit.offset : 0.0, 0, 1, -1e300, 1e300};
    double sum = 0, sum2 = 0, lo = std::numeric_limits<double>::infinity(), hi = -lo;
    std::size_t count = 0;
    for (auto r : fit_rows) {
      const double y = (*t.values)[r];
      if (!d.stable[r] || std::isinf(y)) continue;
      const double z = transformed(sc, y);
      if (!std::isfinite(z)) {
        throw std::invalid_argument(
            (d.source.empty() ? std::string("data set") : d.source) + ": output '" + t.name +
            "' at row " + std::to_string(r + 1) + ": " + sc.text() +
            " is undefined for y = " + util::number_text(y) + " (a log offset above -y is needed)");
      }
      sum += z;
      sum2 += z * z;
      lo = std::min(lo, z);
      hi = std::max(hi, z);
      ++count;
    }
    if (count < min_patterns) {
      throw std::invalid_argument(d.source + ": only " + std::to_string(count) +
                                  (t.name == "criterion"
                                       ? std::string(" stable patterns")
                                       : " stable patterns with a finite " + t.name) +
                                  " to fit (need at least " + std::to_string(min_patterns) + ")");
    }
    const double n = static_cast<double>(count);
    sc.mean = sum / n;
    sc.std = std::sqrt(std::max(sum2 / n - sc.mean * sc.mean, 0.0));
    if (!(sc.std > 0)) {
      throw std::invalid_argument(
          d.source + ": the " +
          (t.name == "criterion" ? std::string("criterion") : "output '" + t.name + "'") +
          " is constant over the stable patterns");
    }
    const double margin = o.output_bound_margin * (hi - lo);
    sc.min = std::isfinite(margin) ? lo - margin : -1e300;
    sc.max = std::isfinite(margin) ? hi + margin : 1e300;
    sc.validate();
    output_scaling.push_back(sc);
  }
  // A provisional model only for scaling inputs.
  std::vector<int> sizes{static_cast<int>(dims)};
  sizes.insert(sizes.end(), o.hidden.begin(), o.hidden.end());
  sizes.push_back(1);
  const Model scaler(scaling, TargetScaling{}, {Mlp(sizes)}, Mlp(), 1.0, nlohmann::json::object());
  const auto scaled = [&](const std::vector<std::size_t>& rows) {
    Eigen::MatrixXd U(dims, rows.size());
    for (std::size_t k = 0; k < rows.size(); ++k) {
      scaler.scale_inputs(d.inputs[rows[k]].data(), U.col(static_cast<Eigen::Index>(k)).data());
    }
    return U;
  };
  // Per output and member, the patterns it learns from. One-sided (censored) targets: a
  // stable row whose value is +inf, and an unstable row when the output censors them,
  // "z is at least the largest exact z", which tells the network that the output rises
  // towards those rows (for the criterion: the unstable region) instead of extrapolating
  // freely beyond them.
  const int K = static_cast<int>(members.size());
  const std::size_t n_out = targets.size();
  std::vector<MemberData> member_data;  // [output × K + member]
  std::vector<std::size_t> exact_count(n_out, 0), censored_count(n_out, 0);
  for (std::size_t k = 0; k < n_out; ++k) {
    const Target& t = targets[k];
    const OutputScaling& sc = output_scaling[k];
    double max_exact = -std::numeric_limits<double>::infinity();
    for (auto r : fit_rows) {
      if (d.stable[r] && std::isfinite((*t.values)[r])) {
        max_exact = std::max(max_exact, transformed(sc, (*t.values)[r]));
      }
    }
    const double censor_target = (max_exact - sc.mean) / sc.std;
    const auto exact = [&](std::size_t r) {
      return d.stable[r] == 1 && std::isfinite((*t.values)[r]);
    };
    const auto used = [&](std::size_t r) {
      if (d.stable[r]) {
        // +inf is a lower bound; NaN (only in tables assembled by hand) is no value.
        return !std::isnan((*t.values)[r]);
      }
      return t.fit.censor_unstable;
    };
    for (auto r : fit_rows) {
      if (!used(r)) continue;
      ++(exact(r) ? exact_count[k] : censored_count[k]);
    }
    for (const auto& [f, v] : members) {
      const auto with_used = [&](const std::vector<std::size_t>& rows) {
        std::vector<std::size_t> kept;
        for (auto r : rows) {
          if (used(r)) kept.push_back(r);
        }
        return kept;
      };
      const auto fa = with_used(f), va = with_used(v);
      MemberData md;
      md.U = scaled(fa);
      md.Uv = scaled(va);
      const auto fill = [&](const std::vector<std::size_t>& rows, Eigen::VectorXd& tt,
                            Eigen::ArrayXd& cc) {
        tt.resize(static_cast<Eigen::Index>(rows.size()));
        cc.resize(static_cast<Eigen::Index>(rows.size()));
        for (std::size_t j = 0; j < rows.size(); ++j) {
          const bool e = exact(rows[j]);
          tt[static_cast<Eigen::Index>(j)] =
              e ? (transformed(sc, (*t.values)[rows[j]]) - sc.mean) / sc.std : censor_target;
          cc[static_cast<Eigen::Index>(j)] = e ? 0.0 : 1.0;
        }
      };
      fill(fa, md.t, md.c);
      fill(va, md.tv, md.cv);
      member_data.push_back(std::move(md));
    }
  }

  const unsigned threads =
      o.threads ? o.threads : std::max(1U, std::thread::hardware_concurrency());

  // Regressor restarts, for all outputs and members at once (job = output × member ×
  // restart).
  const auto t_reg = Clock::now();
  // The classifier learns from every non-test pattern (stable and not), and is fitted
  // only when they include an unstable one.
  std::vector<std::size_t> cls_rows = fit_rows;
  cls_rows.insert(cls_rows.end(), val_rows.begin(), val_rows.end());
  std::sort(cls_rows.begin(), cls_rows.end());
  std::size_t n_unstable = 0;
  for (auto r : cls_rows) n_unstable += d.stable[r] ? 0 : 1;
  const int per_output = K * o.restarts;
  const int regressor_fits = static_cast<int>(n_out) * per_output;
  const bool classifier_fitted = o.fit_classifier && n_unstable > 0;
  const int total_fits = regressor_fits + (classifier_fitted ? o.classifier_restarts : 0);
  int fits_done = 0;
  std::mutex progress_mutex;
  const auto fitted = [&] {
    if (!o.progress) return;
    std::lock_guard<std::mutex> lock(progress_mutex);
    o.progress(++fits_done, total_fits);
  };
  // Seeds by output name (the criterion keeps the ones it always had), so that a metric is
  // fitted the same whatever other outputs are trained beside it.
  std::vector<unsigned long long> output_key(n_out, 0);
  for (std::size_t k = 1; k < n_out; ++k) output_key[k] = util::fnv1a_64(targets[k].name);
  std::vector<RestartResult> results(static_cast<std::size_t>(regressor_fits));
  // Results are placed by index, so they do not depend on the thread count.
  util::parallel_for(static_cast<std::size_t>(regressor_fits), threads, [&](std::size_t index) {
    const int job = static_cast<int>(index);
    const int k = job / per_output, m = (job % per_output) / o.restarts, r = job % o.restarts;
    const MemberData& md = member_data[static_cast<std::size_t>(k * K + m)];
    results[static_cast<std::size_t>(job)] =
        fit_regressor(sizes,
                      mix(o.seed * 1000003ULL + static_cast<unsigned long long>(m) * 7777ULL +
                          static_cast<unsigned long long>(r) +
                          104729ULL * output_key[static_cast<std::size_t>(k)]),
                      o, md);
    fitted();
  });
  std::vector<Output> outputs(n_out);
  std::vector<std::vector<int>> best_of_member(n_out);
  for (std::size_t k = 0; k < n_out; ++k) {
    outputs[k].scaling = output_scaling[k];
    for (int m = 0; m < K; ++m) {
      const std::size_t first =
          k * static_cast<std::size_t>(per_output) + static_cast<std::size_t>(m * o.restarts);
      int best = 0;
      for (int r = 1; r < o.restarts; ++r) {
        if (results[first + static_cast<std::size_t>(r)].selection_error <
            results[first + static_cast<std::size_t>(best)].selection_error)
          best = r;
      }
      best_of_member[k].push_back(best);
      Mlp net(sizes);
      net.weights = results[first + static_cast<std::size_t>(best)].weights;
      outputs[k].committee.push_back(std::move(net));
    }
  }
  const double regressor_time = seconds_since(t_reg);

  // Classifier, on every non-test pattern (stable and not).
  const auto t_cls = Clock::now();
  Mlp classifier;
  std::vector<int> cls_sizes{static_cast<int>(dims)};
  cls_sizes.insert(cls_sizes.end(), o.classifier_hidden.begin(), o.classifier_hidden.end());
  cls_sizes.push_back(1);
  nlohmann::json cls_info;
  if (!o.fit_classifier) {
    cls_info = {{"kind", "constant"}, {"why", "not fitted (TrainOptions::fit_classifier)"}};
  } else if (n_unstable == 0) {
    cls_info = {{"kind", "constant"}, {"why", "no unstable pattern among the training data"}};
  } else {
    const Eigen::MatrixXd Uc = scaled(cls_rows);
    Eigen::VectorXd y(cls_rows.size()), cw(cls_rows.size());
    const double n_all = static_cast<double>(cls_rows.size());
    const double n_u = static_cast<double>(n_unstable), n_s = n_all - n_u;
    for (std::size_t k = 0; k < cls_rows.size(); ++k) {
      const bool s = d.stable[cls_rows[k]] == 1;
      y[static_cast<Eigen::Index>(k)] = s ? 1.0 : 0.0;
      // Each class carries half the total weight: with a few per cent unstable, an
      // unweighted fit would call everything stable.
      cw[static_cast<Eigen::Index>(k)] = n_all / (2.0 * (s ? n_s : n_u));
    }
    std::vector<RestartResult> cres(static_cast<std::size_t>(o.classifier_restarts));
    util::parallel_for(
        static_cast<std::size_t>(o.classifier_restarts), threads, [&](std::size_t index) {
          const int r = static_cast<int>(index);
          cres[static_cast<std::size_t>(r)] = fit_classifier(
              cls_sizes, mix(o.seed * 7919ULL + 0xC1A55ULL + static_cast<unsigned long long>(r)), o,
              Uc, y, cw);
          fitted();
        });
    int cbest = 0;
    for (int r = 1; r < o.classifier_restarts; ++r) {
      if (cres[r].selection_error < cres[cbest].selection_error) cbest = r;
    }
    classifier = Mlp(cls_sizes);
    classifier.weights = cres[static_cast<std::size_t>(cbest)].weights;
    cls_info = {{"kind", "mlp"},
                {"layers", cls_sizes},
                {"objective", "class-weighted cross-entropy + weight decay"},
                {"weight_decay", o.classifier_weight_decay},
                {"restarts", o.classifier_restarts},
                {"best_restart", cbest},
                {"iterations", cres[static_cast<std::size_t>(cbest)].iterations},
                {"patterns", cls_rows.size()},
                {"unstable_patterns", n_unstable}};
  }
  const double classifier_time = seconds_since(t_cls);

  nlohmann::json log_offsets = nlohmann::json::object();
  for (const auto& s : scaling) {
    if (s.log) log_offsets[s.name] = s.log_offset;
  }
  // Per output, what its fit was (the criterion's also as the top-level keys, as before).
  nlohmann::json output_info = nlohmann::json::array();
  for (std::size_t k = 0; k < n_out; ++k) {
    const RestartResult& first = results[k * static_cast<std::size_t>(per_output) +
                                         static_cast<std::size_t>(best_of_member[k].front())];
    output_info.push_back(
        {{"name", targets[k].name},
         {"transform", output_scaling[k].text()},
         {"unstable_rows", targets[k].fit.censor_unstable ? "censored" : "left out"},
         {"exact_targets", exact_count[k]},
         {"censored_targets", censored_count[k]},
         {"best_restart", best_of_member[k]},
         {"iterations", first.iterations},
         {"termination", first.termination}});
  }
  nlohmann::json info = {
      {"trainer",
       {{"name", trainer_name(o.trainer)},
        {"layers", sizes},
        {"seed", o.seed},
        {"restarts", o.restarts},
        {"committee", o.committee},
        {"best_restart", best_of_member.front()},
        {"iterations", output_info[0]["iterations"]},
        {"termination", output_info[0]["termination"]},
        {"max_iterations", o.max_iterations},
        {"patience", o.patience},
        {"weight_decay", o.weight_decay},
        {"test_fraction", o.test_fraction},
        {"validation_fraction", o.validation_fraction},
        {"log_offsets", log_offsets},
        {"output_bound_margin", o.output_bound_margin},
        {"unstable_patterns",
         o.censored_unstable
             ? "censored in the criterion's regressor (log C at least the largest stable log C); "
               "the classifier learns them"
             : "excluded from the criterion's regressor; the classifier learns them"},
        {"outputs", output_info},
        {"classifier", cls_info}}},
      {"metrics", nlohmann::json::object()},
      {"provenance",
       {{"data", d.source},
        {"data_provenance", d.provenance},
        {"patterns", N},
        {"fit_patterns", fit_rows.size()},
        {"validation_patterns", val_rows.size()},
        {"test_patterns", test_rows.size()}}},
      {"flextune_version", data::kFlextuneVersion}};

  TrainSummary report;
  report.model = Model(scaling, std::move(outputs), std::move(classifier), 1.0, info);
  for (std::size_t k = 0; k < n_out; ++k) {
    OutputSummary os;
    os.name = targets[k].name;
    os.transform = output_scaling[k].text();
    os.train = evaluate_fit(report.model, d, fit_rows, k);
    os.validation = val_rows.empty() ? FitMetrics{} : evaluate_fit(report.model, d, val_rows, k);
    os.test = test_rows.empty() ? FitMetrics{} : evaluate_fit(report.model, d, test_rows, k);
    os.exact = exact_count[k];
    os.censored = censored_count[k];
    os.best_restart = best_of_member[k].front();
    for (int job = 0; job < per_output; ++job) {
      const MemberData& md =
          member_data[k * static_cast<std::size_t>(K) + static_cast<std::size_t>(job / o.restarts)];
      const Eigen::Index n = md.Uv.cols() > 0 ? md.Uv.cols() : md.U.cols();
      os.restart_selection_mse.push_back(
          results[k * static_cast<std::size_t>(per_output) + static_cast<std::size_t>(job)]
              .selection_error *
          2.0 / static_cast<double>(std::max<Eigen::Index>(1, n)));
    }
    report.outputs.push_back(std::move(os));
  }
  report.class_train = evaluate_classifier(report.model, d, cls_rows);
  report.class_test =
      test_rows.empty() ? ClassMetrics{} : evaluate_classifier(report.model, d, test_rows);
  report.train_patterns = fit_rows.size();
  report.validation_patterns = val_rows.size();
  report.test_patterns = test_rows.size();
  report.regressor_time_s = regressor_time;
  report.classifier_time_s = classifier_time;
  report.test_rows = test_rows;
  report.wall_time_s = seconds_since(t_start);
  report.model.info()["metrics"] = report.to_json();
  return report;
}

namespace {

nlohmann::json output_json(const OutputSummary& o, bool validation, bool test) {
  nlohmann::json j = {{"name", o.name},
                      {"transform", o.transform},
                      {"exact_targets", o.exact},
                      {"censored_targets", o.censored},
                      {"train", to_json(o.train)}};
  if (validation) j["validation"] = to_json(o.validation);
  if (test) j["test"] = to_json(o.test);
  return j;
}

}  // namespace

nlohmann::json TrainSummary::to_json() const {
  const OutputSummary& c = criterion();
  nlohmann::json j = {
      {"train", surrogate::to_json(c.train)},
      {"classifier_train", surrogate::to_json(class_train)},
      {"patterns",
       {{"train", train_patterns}, {"validation", validation_patterns}, {"test", test_patterns}}},
      {"best_restart", c.best_restart},
      {"restart_selection_mse", c.restart_selection_mse},
      {"regressor_time_s", regressor_time_s},
      {"classifier_time_s", classifier_time_s},
      {"wall_time_s", wall_time_s}};
  if (validation_patterns) j["validation"] = surrogate::to_json(c.validation);
  if (test_patterns) {
    j["test"] = surrogate::to_json(c.test);
    j["classifier_test"] = surrogate::to_json(class_test);
  }
  nlohmann::json outs = nlohmann::json::array();
  for (const OutputSummary& o : outputs) {
    outs.push_back(output_json(o, validation_patterns > 0, test_patterns > 0));
  }
  j["outputs"] = outs;
  return j;
}

std::string TrainSummary::brief_report() const {
  std::ostringstream out;
  out.precision(4);
  const OutputSummary& c = criterion();
  const auto line = [&](const char* name, const FitMetrics& m) {
    out << "  " << name << ": " << m.count << " stable patterns, log C: NMSE " << m.nmse_log
        << ", r " << m.r_log << "; C: NMSE " << m.nmse << ", r " << m.r << "\n";
  };
  const auto cls = [&](const char* name, const ClassMetrics& m) {
    out << "  " << name << " classifier: " << m.unstable_flagged << "/" << m.unstable
        << " unstable flagged, " << m.stable_flagged << "/" << m.stable
        << " stable wrongly flagged\n";
  };
  line("train", c.train);
  if (validation_patterns) line("validation", c.validation);
  if (test_patterns) line("test", c.test);
  for (std::size_t k = 1; k < outputs.size(); ++k) {
    const OutputSummary& o = outputs[k];
    const FitMetrics& m = test_patterns ? o.test : o.train;
    out << "  " << o.name << " (" << o.transform << "), " << (test_patterns ? "test" : "train")
        << ": " << m.count << " patterns, NMSE " << m.nmse << ", r " << m.r << "\n";
  }
  cls("train", class_train);
  if (test_patterns) cls("test", class_test);
  out << "  best of " << c.restart_selection_mse.size() << " restarts: #" << c.best_restart
      << "; training " << wall_time_s << " s (regressor " << regressor_time_s << " s, classifier "
      << classifier_time_s << " s)\n";
  return out.str();
}

std::string TrainSummary::full_report() const {
  std::ostringstream out;
  out.precision(4);
  out << "split: " << train_patterns << " fitting, " << validation_patterns << " validation, "
      << test_patterns << " test patterns\n";
  const auto line = [&](const char* set, const FitMetrics& m) {
    out << "    " << set << ": " << m.count << " patterns, NMSE " << m.nmse << ", r " << m.r
        << "; transformed: NMSE " << m.nmse_log << ", r " << m.r_log << "\n";
  };
  for (const OutputSummary& o : outputs) {
    out << "  " << o.name << " (fitted as " << o.transform << "; " << o.exact << " exact and "
        << o.censored << " one-sided targets)\n";
    line("train", o.train);
    if (validation_patterns) line("validation", o.validation);
    if (test_patterns) line("test", o.test);
    out << "    restart selection errors (MSE, standardised):";
    for (double e : o.restart_selection_mse) out << " " << e;
    out << "\n";
  }
  const auto cls = [&](const char* name, const ClassMetrics& m) {
    out << "  " << name << " classifier: " << m.unstable_flagged << "/" << m.unstable
        << " unstable flagged, " << m.stable_flagged << "/" << m.stable
        << " stable wrongly flagged\n";
  };
  cls("train", class_train);
  if (test_patterns) cls("test", class_test);
  out << "  training " << wall_time_s << " s (regressors " << regressor_time_s << " s, classifier "
      << classifier_time_s << " s)\n";
  return out.str();
}

}  // namespace flextune::surrogate
