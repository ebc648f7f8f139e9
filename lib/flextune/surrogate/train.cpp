#include <flextune/surrogate/train.hpp>

#include <flextune/data/design.hpp>
#include <flextune/surrogate/lm.hpp>
#include <flextune/surrogate/metrics.hpp>
#include <flextune/surrogate/scg.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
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

// Runs job(i) for i in [0, count) on up to `threads` threads; results are placed by index,
// so they do not depend on the thread count. The first exception is rethrown.
template <class Job>
void parallel_for(int count, unsigned threads, const Job& job) {
  std::atomic<int> next{0};
  std::exception_ptr failure;
  std::mutex m;
  const auto worker = [&] {
    for (int i = next++; i < count; i = next++) {
      try {
        job(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(m);
        if (!failure) failure = std::current_exception();
      }
    }
  };
  const unsigned n = std::max(1U, std::min<unsigned>(threads, static_cast<unsigned>(count)));
  std::vector<std::thread> pool;
  for (unsigned t = 1; t < n; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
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

}  // namespace

FitMetrics evaluate_fit(const Model& model, const data::Dataset& d,
                        const std::vector<std::size_t>& rows_in) {
  check_names(model, d);
  std::vector<double> c, c_hat, lc, lc_hat;
  for (std::size_t row : all_rows(d, rows_in)) {
    if (!d.stable[row]) continue;
    check_domain(model, d, row);
    const double l = model.predict_log(d.inputs[row].data());
    c.push_back(d.criterion[row]);
    c_hat.push_back(std::exp(l));
    lc.push_back(std::log(std::max(d.criterion[row], std::numeric_limits<double>::min())));
    lc_hat.push_back(l);
  }
  FitMetrics m;
  m.count = c.size();
  m.nmse = metric_or_nan([&] { return nmse(c, c_hat); });
  m.r = metric_or_nan([&] { return pearson_r(c, c_hat); });
  m.nmse_log = metric_or_nan([&] { return nmse(lc, lc_hat); });
  m.r_log = metric_or_nan([&] { return pearson_r(lc, lc_hat); });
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

TrainSummary train(const data::Dataset& d, const TrainOptions& o) {
  const auto t_start = Clock::now();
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
  const auto stable_of = [&](const std::vector<std::size_t>& rows) {
    std::vector<std::size_t> s;
    for (auto r : rows) {
      if (d.stable[r]) s.push_back(r);
    }
    return s;
  };
  const auto fit_stable = stable_of(fit_rows), val_stable = stable_of(val_rows);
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
  const std::size_t min_patterns = 5;
  if (fit_stable.size() < min_patterns) {
    throw std::invalid_argument(d.source + ": only " + std::to_string(fit_stable.size()) +
                                " stable patterns to fit (need at least " +
                                std::to_string(min_patterns) + ")");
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
  const auto log_c = [&](std::size_t r) {
    return std::log(std::max(d.criterion[r], std::numeric_limits<double>::min()));
  };
  TargetScaling target;
  double max_stable_log = 0;
  {
    double sum = 0, sum2 = 0, lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (auto r : fit_stable) {
      const double l = log_c(r);
      sum += l;
      sum2 += l * l;
      lo = std::min(lo, l);
      hi = std::max(hi, l);
    }
    const double n = static_cast<double>(fit_stable.size());
    target.mean_log = sum / n;
    target.std_log = std::sqrt(std::max(sum2 / n - target.mean_log * target.mean_log, 0.0));
    if (!(target.std_log > 0)) {
      throw std::invalid_argument(d.source +
                                  ": the criterion is constant over the stable patterns");
    }
    max_stable_log = hi;
    const double margin = o.output_bound_margin * (hi - lo);
    target.min_log = std::isfinite(margin) ? lo - margin : -1e300;
    target.max_log = std::isfinite(margin) ? hi + margin : 1e300;
  }
  // A provisional model only for scaling inputs.
  std::vector<int> sizes{static_cast<int>(dims)};
  sizes.insert(sizes.end(), o.hidden.begin(), o.hidden.end());
  sizes.push_back(1);
  const Model scaler(scaling, target, {Mlp(sizes)}, Mlp(), 1.0, nlohmann::json::object());
  const auto scaled = [&](const std::vector<std::size_t>& rows) {
    Eigen::MatrixXd U(dims, rows.size());
    for (std::size_t k = 0; k < rows.size(); ++k) {
      scaler.scale_inputs(d.inputs[rows[k]].data(), U.col(static_cast<Eigen::Index>(k)).data());
    }
    return U;
  };
  // Unstable patterns join as censored targets when asked: "log C is at least the largest
  // stable value", which tells the network that C rises towards the unstable region.
  const double censor_target = (max_stable_log - target.mean_log) / target.std_log;
  std::vector<MemberData> member_data;
  for (const auto& [f, v] : members) {
    const auto with_unstable = [&](const std::vector<std::size_t>& rows) {
      std::vector<std::size_t> used;
      for (auto r : rows) {
        if (d.stable[r] || o.censored_unstable) used.push_back(r);
      }
      return used;
    };
    const auto fa = with_unstable(f), va = with_unstable(v);
    MemberData md;
    md.U = scaled(fa);
    md.Uv = scaled(va);
    const auto censor = [&](const std::vector<std::size_t>& rows, Eigen::VectorXd& tt,
                            Eigen::ArrayXd& cc) {
      tt.resize(static_cast<Eigen::Index>(rows.size()));
      cc.resize(static_cast<Eigen::Index>(rows.size()));
      for (std::size_t k = 0; k < rows.size(); ++k) {
        const bool s = d.stable[rows[k]] == 1;
        tt[static_cast<Eigen::Index>(k)] =
            s ? (log_c(rows[k]) - target.mean_log) / target.std_log : censor_target;
        cc[static_cast<Eigen::Index>(k)] = s ? 0.0 : 1.0;
      }
    };
    censor(fa, md.t, md.c);
    censor(va, md.tv, md.cv);
    member_data.push_back(std::move(md));
  }

  const unsigned threads =
      o.threads ? o.threads : std::max(1U, std::thread::hardware_concurrency());

  // Regressor restarts, for all members at once (job = member × restart).
  const auto t_reg = Clock::now();
  const int K = static_cast<int>(members.size());
  // The classifier learns from every non-test pattern (stable and not), and is fitted
  // only when they include an unstable one.
  std::vector<std::size_t> cls_rows = fit_rows;
  cls_rows.insert(cls_rows.end(), val_rows.begin(), val_rows.end());
  std::sort(cls_rows.begin(), cls_rows.end());
  std::size_t n_unstable = 0;
  for (auto r : cls_rows) n_unstable += d.stable[r] ? 0 : 1;
  const int total_fits = K * o.restarts + (n_unstable > 0 ? o.classifier_restarts : 0);
  int fits_done = 0;
  std::mutex progress_mutex;
  const auto fitted = [&] {
    if (!o.progress) return;
    std::lock_guard<std::mutex> lock(progress_mutex);
    o.progress(++fits_done, total_fits);
  };
  std::vector<RestartResult> results(static_cast<std::size_t>(K * o.restarts));
  parallel_for(K * o.restarts, threads, [&](int job) {
    const int m = job / o.restarts, r = job % o.restarts;
    const MemberData& md = member_data[static_cast<std::size_t>(m)];
    results[static_cast<std::size_t>(job)] =
        fit_regressor(sizes,
                      mix(o.seed * 1000003ULL + static_cast<unsigned long long>(m) * 7777ULL +
                          static_cast<unsigned long long>(r)),
                      o, md);
    fitted();
  });
  std::vector<Mlp> regressors;
  std::vector<int> best_of_member;
  for (int m = 0; m < K; ++m) {
    int best = 0;
    for (int r = 1; r < o.restarts; ++r) {
      if (results[m * o.restarts + r].selection_error <
          results[m * o.restarts + best].selection_error)
        best = r;
    }
    best_of_member.push_back(best);
    Mlp net(sizes);
    net.weights = results[static_cast<std::size_t>(m * o.restarts + best)].weights;
    regressors.push_back(std::move(net));
  }
  const int best = best_of_member.front();
  const double regressor_time = seconds_since(t_reg);

  // Classifier, on every non-test pattern (stable and not).
  const auto t_cls = Clock::now();
  Mlp classifier;
  std::vector<int> cls_sizes{static_cast<int>(dims)};
  cls_sizes.insert(cls_sizes.end(), o.classifier_hidden.begin(), o.classifier_hidden.end());
  cls_sizes.push_back(1);
  nlohmann::json cls_info;
  if (n_unstable == 0) {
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
    parallel_for(o.classifier_restarts, threads, [&](int r) {
      cres[static_cast<std::size_t>(r)] = fit_classifier(
          cls_sizes, mix(o.seed * 7919ULL + 0xC1A55ULL + static_cast<unsigned long long>(r)), o, Uc,
          y, cw);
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
  nlohmann::json info = {
      {"trainer",
       {{"name", trainer_name(o.trainer)},
        {"layers", sizes},
        {"seed", o.seed},
        {"restarts", o.restarts},
        {"committee", o.committee},
        {"best_restart", best_of_member},
        {"iterations", results[static_cast<std::size_t>(best)].iterations},
        {"termination", results[static_cast<std::size_t>(best)].termination},
        {"max_iterations", o.max_iterations},
        {"patience", o.patience},
        {"test_fraction", o.test_fraction},
        {"validation_fraction", o.validation_fraction},
        {"log_offsets", log_offsets},
        {"output_bound_margin", o.output_bound_margin},
        {"unstable_patterns", "excluded from the regressor; the classifier learns them"},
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
  report.model = Model(scaling, target, std::move(regressors), std::move(classifier), 1.0, info);
  report.train = evaluate_fit(report.model, d, fit_rows);
  report.validation = val_rows.empty() ? FitMetrics{} : evaluate_fit(report.model, d, val_rows);
  report.test = test_rows.empty() ? FitMetrics{} : evaluate_fit(report.model, d, test_rows);
  report.class_train = evaluate_classifier(report.model, d, cls_rows);
  report.class_test =
      test_rows.empty() ? ClassMetrics{} : evaluate_classifier(report.model, d, test_rows);
  report.train_patterns = fit_rows.size();
  report.validation_patterns = val_rows.size();
  report.test_patterns = test_rows.size();
  report.best_restart = best;
  for (int job = 0; job < K * o.restarts; ++job) {
    const MemberData& md = member_data[static_cast<std::size_t>(job / o.restarts)];
    const Eigen::Index n = md.Uv.cols() > 0 ? md.Uv.cols() : md.U.cols();
    report.restart_validation_nmse.push_back(
        results[static_cast<std::size_t>(job)].selection_error * 2.0 /
        static_cast<double>(std::max<Eigen::Index>(1, n)));
  }
  report.regressor_time_s = regressor_time;
  report.classifier_time_s = classifier_time;
  report.test_rows = test_rows;
  report.wall_time_s = seconds_since(t_start);
  nlohmann::json metrics = {{"train", to_json(report.train)},
                            {"classifier_train", to_json(report.class_train)},
                            {"training_time_s", report.wall_time_s}};
  if (!val_rows.empty()) metrics["validation"] = to_json(report.validation);
  if (!test_rows.empty()) {
    metrics["test"] = to_json(report.test);
    metrics["classifier_test"] = to_json(report.class_test);
  }
  report.model.info()["metrics"] = metrics;
  return report;
}

nlohmann::json TrainSummary::to_json() const {
  nlohmann::json j = {
      {"train", surrogate::to_json(train)},
      {"classifier_train", surrogate::to_json(class_train)},
      {"patterns",
       {{"train", train_patterns}, {"validation", validation_patterns}, {"test", test_patterns}}},
      {"best_restart", best_restart},
      {"restart_selection_mse", restart_validation_nmse},
      {"regressor_time_s", regressor_time_s},
      {"classifier_time_s", classifier_time_s},
      {"wall_time_s", wall_time_s}};
  if (validation_patterns) j["validation"] = surrogate::to_json(validation);
  if (test_patterns) {
    j["test"] = surrogate::to_json(test);
    j["classifier_test"] = surrogate::to_json(class_test);
  }
  return j;
}

std::string TrainSummary::brief_report() const {
  std::ostringstream out;
  out.precision(4);
  const auto line = [&](const char* name, const FitMetrics& m) {
    out << "  " << name << ": " << m.count << " stable patterns, log C: NMSE " << m.nmse_log
        << ", r " << m.r_log << "; C: NMSE " << m.nmse << ", r " << m.r << "\n";
  };
  const auto cls = [&](const char* name, const ClassMetrics& m) {
    out << "  " << name << " classifier: " << m.unstable_flagged << "/" << m.unstable
        << " unstable flagged, " << m.stable_flagged << "/" << m.stable
        << " stable wrongly flagged\n";
  };
  line("train", train);
  if (validation_patterns) line("validation", validation);
  if (test_patterns) line("test", test);
  cls("train", class_train);
  if (test_patterns) cls("test", class_test);
  out << "  best of " << restart_validation_nmse.size() << " restarts: #" << best_restart
      << "; training " << wall_time_s << " s (regressor " << regressor_time_s << " s, classifier "
      << classifier_time_s << " s)\n";
  return out.str();
}

std::string TrainSummary::full_report() const {
  std::ostringstream out;
  out.precision(4);
  out << brief_report();
  out << "  split: " << train_patterns << " fitting, " << validation_patterns << " validation, "
      << test_patterns << " test patterns\n";
  out << "  restart selection errors (MSE on the standardised target):";
  for (double e : restart_validation_nmse) out << " " << e;
  out << "\n";
  return out.str();
}

}  // namespace flextune::surrogate
