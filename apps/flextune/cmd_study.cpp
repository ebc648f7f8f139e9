// flextune study: the study file's template, key reference and check; and the run of
// `flextune tune --study s.json` (the tune command parses the options and calls it here).
#include "cli_common.hpp"
#include "commands.hpp"

#include <flextune/io/atomic_file.hpp>
#include <flextune/io/plot.hpp>
#include <flextune/surrogate/model.hpp>
#include <flextune/tune/default_surrogate.hpp>
#include <flextune/tune/robust.hpp>
#include <flextune/tune/study.hpp>
#include <flextune/util/number_text.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>

namespace flextune::cli {

namespace {

// The exit status of a tuning by its verdict (docs/interfaces.md): 0 feasible, 3 not; the
// reason on stderr.
int verdict_status(const tune::TuneSummary& summary, const std::string& where) {
  if (summary.feasible) return 0;
  if (!summary.settled) {
    std::fprintf(stderr, "flextune: no settled gain found in bounds%s%s\n", where.c_str(),
                 summary.stable ? "" : " (the least-violating design printed is unstable)");
  }
  std::string violated;
  for (const tune::RequirementCheck& c : summary.requirements) {
    if (c.holds) continue;
    violated += (violated.empty() ? "" : ", ") + c.metric + " " +
                (std::isnan(c.oracle) ? std::string("not reached") : util::number_text(c.oracle)) +
                " > " + util::number_text(c.upper_bound);
  }
  if (!violated.empty()) {
    std::fprintf(stderr, "flextune: not feasible%s: requirements violated: %s\n", where.c_str(),
                 violated.c_str());
  }
  return 3;
}

// A study with an uncertainty set: tune_robust, its report, the plot of J across the set.
int run_robust_study(const TuneStudyOptions& o, tune::Study& study) {
  tune::RobustRequest robust;
  robust.nominal = study.request;
  robust.uncertainty = study.uncertainty;
  robust.robust = study.robust;
  robust.curve_points = o.plot_path.empty() && !o.json ? 0 : 26;
  const tune::RobustSummary summary =
      in_study_terms(o.study_path, [&] { return tune::tune_robust(robust); });
  if (o.json) {
    print_json(summary.to_json());
  } else {
    std::printf("%s", summary.full_report().c_str());
  }
  if (!o.plot_path.empty() && !summary.tuned.gains.empty()) {
    std::string title = "robust (" + summary.robust.name() + ") and nominal gains across " +
                        summary.robust_curve.parameter;
    if (summary.parameter_names.size() > 1) title += " (the other parameters nominal)";
    tune::plot_robust_curves(summary, o.plot_path, title);
  }
  return verdict_status(summary.tuned, " at every point of the set");
}

}  // namespace

int run_tune_study(const TuneStudyOptions& o) {
  io::check_outputs({{"--plot", o.plot_path}}, {{"--study", o.study_path},
                                                {"--model", o.model_path},
                                                archive_input(o.archive),
                                                archive_lock_input(o.archive)});
  if (!o.plot_path.empty()) io::check_plot_path(o.plot_path);
  tune::Study study = tune::load_study(o.study_path);
  tune::TuneRequest& request = study.request;
  request.allow_model_mismatch = o.allow_model_mismatch;
  const bool needs_model = tune::uses_surrogate(request.strategy);
  if (!o.model_path.empty() && !needs_model) {
    throw std::invalid_argument("--model: the study's " +
                                std::string(tune::strategy_name(request.strategy)) +
                                " strategy uses the simulator only, no model");
  }
  if (o.allow_model_mismatch && !needs_model) {
    throw std::invalid_argument("--allow-model-mismatch: the study's " +
                                std::string(tune::strategy_name(request.strategy)) +
                                " strategy uses no model");
  }
  surrogate::Model model;
  if (needs_model) {
    if (!o.model_path.empty()) {
      model = load_model_file(o.model_path);
    } else {
      // The library says which network the study needs (its metrics, domain and oracle).
      model = in_study_terms(o.study_path, [&] {
        return std::move(
            build_default_surrogate(tune::default_surrogate_options(request, study.uncertainty))
                .model);
      });
    }
    request.model = &model;  // tune() checks it was made for this study's oracle
  }
  const auto archive = open_archive(o.archive);  // the nominal tunings' oracle runs
  request.archive = archive.get();
  if (!study.uncertainty.empty()) return run_robust_study(o, study);
  const tune::TuneSummary summary = in_study_terms(o.study_path, [&] {
    const LearnProgressLine progress(request);
    return tune::tune(request);
  });

  if (o.json) {
    print_json(summary.to_json());
  } else {
    std::printf("%s", summary.full_report().c_str());
  }
  // Plotted after the result is printed: a plot that cannot be written must not lose it.
  if (!o.plot_path.empty() && !summary.gains.empty()) {
    tune::plot_study_response(study, summary, o.plot_path);
  }
  return verdict_status(summary, "");
}

namespace {

struct StudyCliOptions {
  bool print_template = false;
  bool print_keys = false;
  std::string check_path;
};

}  // namespace

void add_study_command(CLI::App& app) {
  auto o = std::make_shared<StudyCliOptions>();
  CLI::App* cmd = app.add_subcommand(
      "study", "study files for tune --study: an example, the keys explained, a check");
  CLI::Option* print_template = cmd->add_flag(
      "--template", o->print_template,
      "print an example study (JSON; flextune study --template > s.json, then edit it)");
  CLI::Option* print_keys =
      cmd->add_flag("--keys", o->print_keys, "print every key with its unit, rule and default");
  CLI::Option* check = cmd->add_option(
      "--check", o->check_path, "read a study file and print the request it means, or refuse it");
  print_template->excludes(print_keys)->excludes(check);
  print_keys->excludes(check);
  cmd->callback([o] {
    if (o->print_template) {
      std::printf("%s", tune::study_template().c_str());
    } else if (o->print_keys) {
      std::printf("%s", tune::study_key_reference().c_str());
    } else if (!o->check_path.empty()) {
      std::printf("%s", tune::describe_study(tune::load_study(o->check_path)).c_str());
    } else {
      throw std::invalid_argument("study: give --template, --keys or --check FILE");
    }
  });
}

}  // namespace flextune::cli
