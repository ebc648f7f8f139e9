// Training a surrogate from a data set (DESIGN §5): split, scale, fit the regressor on
// log C of the stable patterns by SCG or Levenberg–Marquardt with restarts and early
// stopping, fit the feasibility classifier on the stable flag, and report the metrics.
// With TrainOptions::outputs, each named metric column gets a committee of its own, fitted
// the same way on its own transform (TrainOptions::output_fits).
//
// Unstable patterns: they have no criterion (+∞), so the regressor never sees them; its
// output is bounded to the range of log C it was trained on, and the classifier, trained
// on every pattern, tells where it must not be trusted. The tuner treats p < 0.5 as
// infeasible.
#pragma once

#include <flextune/data/dataset.hpp>
#include <flextune/surrogate/model.hpp>

#include <functional>
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace flextune::surrogate {

/// Upper bound of the iteration caps (a larger one is a typo: 3000 is the default).
inline constexpr int kMaxIterations = 1'000'000;

/// How a metric output's targets are fitted. Stable rows whose value is +inf (a run that
/// never settles, a rise that never completes) are always one-sided targets: z at least
/// the largest finite z fitted, penalised only below it, as unstable criteria are.
struct OutputFit {
  bool log = true;    ///< fit z = log(y + offset), else z = y
  double offset = 0;  ///< log only: finite, and y + offset > 0 for every value fitted
  /// Unstable rows (whose values are what the run had up to its divergence) as one-sided
  /// targets like the unstable criteria; false: left out of this output's fit.
  bool censor_unstable = true;
};

/// The defaults of TrainOptions::output_fits, by metric name, chosen by measurement:
/// log(y) for every metric but overshoot (log(y + 1) %) and the final error
/// (log(y + 1e-4) deg); unstable rows censored for settling time, overshoot, peak |u| and
/// final error, left out for the integrals, rise time and peak tip deflection.
///
/// Measured by 5-fold cross-validation on the default surrogate's training set alone (400
/// LHS patterns, default domain, seed 1, default training options; `benchmarks/
/// metric_surrogate --choose`), pooled over the held-out folds' stable rows, repeated with
/// two sets of initial weights (the seeds before and after they were tied to the output's
/// name). Rule: for settling time, overshoot and peak |u|, which requirements bound, the
/// fewest wrong holds/violated verdicts at the bounds settling 2.5 and 3 s, overshoot 2 and
/// 5 %, peak |u| 250 and 300 V (summed over both repetitions, 389 stable rows each); for
/// the others the lowest NMSE on the metric in its unit (mean of both). Figures (NMSE or
/// wrong verdicts; "/ out": unstable rows left out instead of censored):
///   integral_delta_sq     linear 0.71, log 0.483 / out 0.456
///   integral_t_delta_sq   linear 0.91, log 0.566 / out 0.525
///   ise_error             linear 1.70, log 1.68 / out 0.984
///   itae_error            linear 0.81, log 0.510 / out 0.479
///   settling_time_s       linear 43, log 37 / out 40 wrong
///   overshoot_percent     linear 92, log(y + 0.01) 21, log(y + 0.1) 15 / out 13,
///                         log(y + 1) 10 wrong
///   rise_time_s           linear 0.127 / out 0.00102, log 0.108 / out 0.00099
///   peak_abs_command_V    linear 38, log 27 / out 32 wrong
///   final_error_deg       linear 0.99, log(y + 1e-5) 1.03, log(y + 1e-4) 0.85 / out 1.01,
///                         log(y + 1e-3) 0.95
///   peak_tip_deflection_m linear 0.297, log 0.290 / out 0.197
/// The NMSE on the metric is decided by a few very large values of nearly unstable runs
/// (overshoot up to 880 %, final error up to 55°, ISE up to 6 rad² s): on the transformed
/// scale the chosen fits reach NMSE 0.001–0.06 and r ≥ 0.97, the final error 0.39 and 0.80.
/// Differences below about 10 % changed sign between the two repetitions (they are the
/// initial weights' noise); the choices above are the pooled ones. Overshoot is 0 on 13 %
/// of the stable runs, the final error's median is 9e-5 deg; a +inf value (an unsettled
/// run: 5 of 389) is always a one-sided target.
std::map<std::string, OutputFit> default_output_fits();

/// How the regressors are fitted: scaled conjugate gradient (Møller 1993) or
/// Levenberg–Marquardt (Ceres).
enum class Trainer { scg, lm };
/// "scg", "lm" (the CLI's and the model file's names).
std::string_view trainer_name(Trainer trainer);
/// Throws std::invalid_argument naming the value and the accepted names.
Trainer parse_trainer(std::string_view name);
std::vector<std::string> trainer_names();

struct TrainOptions {
  /// Hidden layer sizes (each 1..256, at least one layer); the chapter's is {5, 7}. The
  /// default was chosen by measurement (220 LHS patterns, 484 fresh stable test patterns,
  /// five seeds, mean NMSE of log C; committee 5 × 4 restarts): 5-7 0.018, 10-10 0.016,
  /// 20-20 0.015, 10-10-10 0.010, 8-8-8 0.0097, 20-20-20 0.015.
  std::vector<int> hidden = {8, 8, 8};
  Trainer trainer = Trainer::scg;
  unsigned seed = 1;
  /// Random initialisations; the one with the lowest validation error is kept. ≥ 1.
  /// Default 4 (with a committee of 10; see `committee`): on eight 220-pattern adaptive
  /// designs (seeds 21-28) scored on four independent validation sets of ~200 stable
  /// uniform-random patterns (seeds 5001-5004; never used for reporting), mean NMSE of
  /// log C 0.0105 with 2 (two sets of initial weights: 0.0109, 0.0101), 0.0089 with 4
  /// (0.0088, 0.0090), for twice the training time; a committee of 20 × 2 0.0097 (twice
  /// the prediction cost too), patience 1200 0.0106, weight decay 1e-3 0.0118
  /// (benchmarks/surrogate_accuracy; docs/surrogate.md).
  int restarts = 4;
  /// Fraction of the patterns held out for the test report, in [0, 0.9].
  double test_fraction = 0.2;
  /// Fraction of the remaining patterns used for early stopping and choosing among
  /// restarts, in [0, 0.5]; 0 disables both (then training error chooses).
  double validation_fraction = 0.2;
  /// Committee size K ≥ 1. K > 1: the non-test patterns are cut into K folds and member k
  /// is early-stopped on fold k and fitted on the others (validation_fraction is then
  /// unused), each with `restarts` initialisations; the model averages their log C. Every
  /// pattern is fitted by K − 1 members, and averaging cancels much of the error that a
  /// single network makes where the data are thin (the stability cliff).
  /// Default 10, by measurement on eight 220-pattern adaptive designs
  /// (surrogate/adaptive_design.hpp) against one set of 1000 random patterns, mean NMSE of
  /// log C: a single 8-8-8 0.03, committee 5 × 4 restarts 0.0130, 10 × 4 0.0102,
  /// 10 × 2 0.0099, 16 × 2 0.0112 (that set also reported the figures, which flatters
  /// them; the fresh-set figures are in docs/surrogate.md). On LHS designs the committee
  /// of 5 already halved a single network's error.
  int committee = 10;
  /// Per restart: iteration cap (1..kMaxIterations; it caps the classifier's fits too),
  /// and stop after this many iterations without a new best validation error (≥ 1; 600
  /// measured slightly better than 300: NMSE of log C 0.0091 vs 0.0097 for the default
  /// network).
  int max_iterations = 3000;
  int patience = 600;
  /// Levenberg–Marquardt takes far larger steps than SCG, so its early stopping waits
  /// fewer iterations without a better validation error (≥ 1).
  int lm_patience = 10;
  /// SCG stops when |E'| falls below this (E is ½ Σ of squared standardised errors).
  double gradient_tolerance = 1e-8;
  /// L2 weight decay of the regressors: E + ½ α |w|² is minimised (α ≥ 0, finite; early
  /// stopping and restart selection still judge the validation error alone). SCG only
  /// (Levenberg–Marquardt with α > 0 is refused). 0: none.
  double weight_decay = 0.0;
  /// Inputs scaled as log(x + offset) instead of linearly, by name; names not in the
  /// data are ignored. Default: Kvc, whose effect on C is roughly logarithmic.
  std::map<std::string, double> log_offsets = {{"kvc", 2e4}, {"theta_ref_deg", 0.0}};
  /// Unstable patterns enter the regressor as censored targets (log C ≥ the largest
  /// stable log C of the training data, a one-sided squared penalty), so that the fit
  /// rises towards the unstable region instead of extrapolating freely beyond the cliff.
  bool censored_unstable = true;
  /// Metric columns of the data set to model beside the criterion, each with a committee
  /// of its own (committee × restarts more fits each). Every name must be a metric column
  /// of the data set (an unknown or missing one is an error naming it); no duplicates.
  std::vector<std::string> outputs;
  /// The transform and unstable-row handling of each output, by name; an output without an
  /// entry is fitted linearly with unstable rows censored.
  std::map<std::string, OutputFit> output_fits = default_output_fits();
  /// Bound predictions of log C to [min, max] of the training targets widened by this
  /// fraction of their range (≥ 0); infinity disables the bound.
  double output_bound_margin = 0.0;
  /// Feasibility classifier: hidden sizes, restarts, L2 weight decay (≥ 0) on
  /// Σ w_class · cross-entropy with classes weighted to equal total weight.
  /// Default by measurement on the arm (220 LHS patterns, 500 fresh): every choice of
  /// {8}, {4, 4} × decay 1e-3, 0.03, 0.1 flags 15 of 16 unstable patterns; {4, 4} with
  /// 0.03 flags none of the 484 stable ones. Too little decay leaves the boundary anywhere
  /// in the gap between the classes (tests/surrogate/test_train_smooth.cpp).
  std::vector<int> classifier_hidden = {4, 4};
  int classifier_restarts = 4;
  double classifier_weight_decay = 0.03;
  int classifier_max_iterations = 1000;  ///< also capped by max_iterations
  /// false: no classifier is fitted (the model calls every input stable), for a caller that
  /// supplies its own, as distill() does with its teacher's.
  bool fit_classifier = true;
  /// Data sets with more patterns are refused (≥ 1): every iteration of every fit passes
  /// over all of them. 200 000 is 900 times the default design (flextune dataset
  /// writes up to 1e7).
  std::size_t max_patterns = 200'000;
  /// Threads for the restarts (0: hardware concurrency). Results do not depend on it.
  unsigned threads = 0;
  /// Called after each network fit (done of total: committee × restarts regressors, then
  /// the classifier's restarts), from one thread at a time; may be empty.
  std::function<void(int done, int total)> progress;

  /// Throws std::invalid_argument naming the field, its value and the rule.
  void validate() const;
};

/// Metrics of one output on the stable patterns where its value is finite: NMSE and
/// Pearson's r on the output in its unit (C for the criterion) and on its transformed scale
/// z (log C for the criterion; for a linear output z = y, so the two pairs agree).
struct FitMetrics {
  std::size_t count = 0;           ///< patterns evaluated
  double nmse = 0, r = 0;          ///< on y
  double nmse_log = 0, r_log = 0;  ///< on z
};

/// The classifier on a set of patterns.
struct ClassMetrics {
  std::size_t stable = 0, stable_flagged = 0;      ///< stable called unstable
  std::size_t unstable = 0, unstable_flagged = 0;  ///< unstable called unstable
};

/// One output's fit.
struct OutputSummary {
  std::string name;
  std::string transform;  ///< OutputScaling::text(), e.g. "log(y + 0.5)"
  FitMetrics train, validation, test;
  std::size_t exact = 0;     ///< fitting targets with a value (stable, finite)
  std::size_t censored = 0;  ///< one-sided fitting targets (+inf values, unstable rows)
  int best_restart = 0;      ///< of the first committee member
  /// Per member × restart: the selection error, mean squared on the standardised target.
  std::vector<double> restart_selection_mse;
};

/// What train() made and how well it fits.
struct TrainSummary {
  Model model;
  std::vector<OutputSummary> outputs;  ///< model.output_names() order: [0] the criterion
  ClassMetrics class_train, class_test;
  std::size_t train_patterns = 0, validation_patterns = 0, test_patterns = 0;
  double regressor_time_s = 0, classifier_time_s = 0, wall_time_s = 0;
  std::vector<std::size_t> test_rows;  ///< rows of the data set held out for testing

  /// The criterion's fit.
  const OutputSummary& criterion() const { return outputs.front(); }
  /// train, validation and test (the criterion's), the classifier, patterns, times, and
  /// "outputs": every output's name, transform and fits.
  nlohmann::json to_json() const;
  /// A few lines for people: the criterion on each set, each other output on the test set
  /// (the training set when none is held out), the classifier, the cost.
  std::string brief_report() const;
  /// Everything: every output on every set on both scales, its censored targets and
  /// restart errors, the classifier, the split and the times.
  std::string full_report() const;
};

/// Trains a model on the data set. Throws std::invalid_argument on bad options, an output
/// that is not a metric column of the data set (check_outputs), or a data set with too few
/// stable patterns.
TrainSummary train(const data::Dataset& data, const TrainOptions& options);

/// Throws std::invalid_argument naming the first of `outputs` that is not a metric column
/// of the data set, and the columns it has.
void check_outputs(const data::Dataset& data, const std::vector<std::string>& outputs);

/// FitMetrics of values y and predictions ŷ, and of the same on the transformed scale (z,
/// ẑ); a figure that cannot be formed (fewer than two values, a constant series) is NaN.
FitMetrics fit_metrics(const std::vector<double>& y, const std::vector<double>& y_hat,
                       const std::vector<double>& z, const std::vector<double>& z_hat);

/// Metrics of output `output` of a model on (some rows of) a data set; rows empty: all
/// rows. Inputs outside the model's domain, and a data set without the output's column, are
/// errors naming the row and variable, or the column.
FitMetrics evaluate_fit(const Model& model, const data::Dataset& data,
                        const std::vector<std::size_t>& rows = {}, std::size_t output = 0);
ClassMetrics evaluate_classifier(const Model& model, const data::Dataset& data,
                                 const std::vector<std::size_t>& rows = {});

/// Summary JSON of the metrics (used in model files and --json output).
nlohmann::json to_json(const FitMetrics& m);
nlohmann::json to_json(const ClassMetrics& m);

}  // namespace flextune::surrogate
