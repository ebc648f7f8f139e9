// flextune train: fits the surrogate network to a data set (DESIGN §5).
#include "cli_common.hpp"
#include "commands.hpp"

#include <flextune/data/dataset.hpp>
#include <flextune/io/atomic_file.hpp>
#include <flextune/io/plot.hpp>
#include <flextune/surrogate/distill.hpp>
#include <flextune/surrogate/train.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>
#include <stdexcept>

namespace flextune::cli {

namespace {

struct TrainCliOptions {
  std::string data_file, out, plot, test_data;
  std::string hidden = "8,8,8";
  std::string classifier_hidden = "4,4";
  std::string log_inputs = "kvc:2e4,theta_ref_deg:0";
  std::string trainer = "scg";
  std::string outputs;  ///< "" (the criterion alone), "all", or names
  surrogate::TrainOptions train;
  std::size_t distill = 0;  ///< synthetic patterns; 0: the network is fitted to the data alone
  bool json = false;
};

std::vector<int> parse_sizes(const std::string& text, const std::string& option) {
  std::vector<int> sizes;
  for (double v : parse_number_list(text, option)) {
    if (v != std::floor(v) || v < 1 || v > surrogate::kMaxLayerWidth) {
      throw std::invalid_argument(option + ": layer size " + std::to_string(v) +
                                  " is not an integer in 1.." +
                                  std::to_string(surrogate::kMaxLayerWidth));
    }
    sizes.push_back(static_cast<int>(v));
  }
  return sizes;
}

// "kvc:2e4,theta_ref_deg:0" (or "none") → {name: offset}.
std::map<std::string, double> parse_log_inputs(const std::string& text) {
  std::map<std::string, double> out;
  if (text == "none" || text.empty()) return out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    const auto colon = item.find(':');
    const std::string name = item.substr(0, colon);
    double offset = 0;
    if (colon != std::string::npos) {
      offset = parse_number_list(item.substr(colon + 1), "--log-inputs " + name).at(0);
    }
    if (name.empty())
      throw std::invalid_argument("--log-inputs: empty input name in '" + text + "'");
    out[name] = offset;
  }
  return out;
}

// --outputs: "all" (every metric column of the data set) or names, comma-separated.
std::vector<std::string> parse_outputs(const std::string& text, const data::Dataset& d) {
  if (text.empty()) return {};
  if (text == "all") {
    if (d.metric_names.empty()) {
      throw std::invalid_argument(
          "--outputs all: " + d.source +
          " has no metric columns (flextune dataset --metrics records them)");
    }
    return d.metric_names;
  }
  std::vector<std::string> names;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    if (item.empty()) throw std::invalid_argument("--outputs: empty name in '" + text + "'");
    names.push_back(item);
  }
  if (text.back() == ',') throw std::invalid_argument("--outputs: empty name in '" + text + "'");
  try {
    surrogate::check_outputs(d, names);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("--outputs: ") + e.what());
  }
  return names;
}

void plot_fit(const surrogate::Model& model, const data::Dataset& d, const std::string& path,
              const std::vector<std::size_t>& test_rows) {
  io::PlotRequest req;
  req.output = path;
  io::PlotData sim{"sim", {}}, net{"net", {}}, test{"test", {}};
  std::vector<char> is_test(d.size(), 0);
  for (auto r : test_rows) is_test[r] = 1;
  int k = 0;
  for (std::size_t r = 0; r < d.size(); ++r) {
    if (!d.stable[r]) continue;
    ++k;
    sim.rows.push_back({double(k), d.criterion[r]});
    const double c = model.predict(d.inputs[r].data());
    (is_test[r] ? test : net).rows.push_back({double(k), c});
  }
  req.data = {sim, net};
  std::string script =
      "set logscale y\nset format y '1e%L'\nset xlabel 'pattern'\n"
      "set ylabel 'criterion C (m^2 s)'\nset key top left\nset grid\n"
      "set title 'Simulator and network criterion per pattern (chapter Fig. 15)'\n"
      "plot $sim with points pt 6 ps 0.8 lc rgb '#1f77b4' title 'simulator', "
      "$net with points pt 2 ps 0.8 lc rgb '#d62728' title 'network (training)'";
  if (!test.rows.empty()) {
    req.data.push_back(test);
    script += ", $test with points pt 3 ps 0.8 lc rgb '#2ca02c' title 'network (test)'";
  }
  req.script = script + "\n";
  io::render_plot(req);
}

void run_train(TrainCliOptions& opt) {
  opt.train.hidden = parse_sizes(opt.hidden, "--hidden");
  opt.train.classifier_hidden = parse_sizes(opt.classifier_hidden, "--classifier-hidden");
  opt.train.log_offsets = parse_log_inputs(opt.log_inputs);
  opt.train.trainer = surrogate::parse_trainer(opt.trainer);
  opt.train.validate();
  surrogate::DistillOptions distill;
  if (opt.distill > 0) {
    distill.patterns = opt.distill;
    distill.validate();
    if (!opt.outputs.empty()) {
      throw std::invalid_argument(
          "--distill fits the criterion alone; drop --outputs or --distill");
    }
  }
  // A data set's sidecar belongs to it: overwriting it breaks a later resume.
  const auto sidecar = [](const std::string& csv) {
    return csv.empty() ? std::string() : data::sidecar_path(csv).string();
  };
  io::check_outputs({{"--out", opt.out}, {"--plot", opt.plot}},
                    {{"--data", opt.data_file},
                     {"--data (its sidecar)", sidecar(opt.data_file)},
                     {"--test-data", opt.test_data},
                     {"--test-data (its sidecar)", sidecar(opt.test_data)}});
  if (!opt.plot.empty()) io::check_plot_path(opt.plot);
  const data::Dataset d = data::load_dataset(opt.data_file);
  if (const std::size_t missing = d.missing_rows(); missing > 0) {
    throw std::invalid_argument(opt.data_file + ": incomplete data set (" +
                                std::to_string(missing) +
                                " rows missing); rerun flextune dataset to resume it");
  }
  for (const auto& [name, offset] : opt.train.log_offsets) {
    (void)offset;
    d.domain.index(name);  // a misspelt --log-inputs name is an error, not ignored
  }
  opt.train.outputs = parse_outputs(opt.outputs, d);
  opt.train.validate();  // duplicate outputs
  data::Dataset extra;
  if (!opt.test_data.empty()) {
    extra = data::load_dataset(opt.test_data);
    // Every output is reported on it too: refused now, not after the training.
    try {
      surrogate::check_outputs(extra, opt.train.outputs);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string("--test-data: ") + e.what());
    }
  }

  surrogate::TrainOptions options = opt.train;
  const bool tty = stderr_is_terminal();
  if (tty) {
    const auto start = std::chrono::steady_clock::now();
    options.progress = [start](int done, int total) {
      const double s =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      std::fprintf(stderr, "\rflextune train: %d/%d network fits, %.1f s", done, total, s);
      std::fflush(stderr);
    };
  }
  surrogate::TrainSummary report =
      opt.distill > 0 ? surrogate::distill(d, options, distill) : surrogate::train(d, options);
  if (tty) std::fprintf(stderr, "\n");
  nlohmann::json result = report.to_json();
  if (opt.distill > 0) result["distillation"] = report.model.info()["distillation"];
  std::vector<surrogate::FitMetrics> extra_fits;  // per output on --test-data
  if (!opt.test_data.empty()) {
    nlohmann::json outputs = nlohmann::json::array();
    for (std::size_t k = 0; k < report.model.output_names().size(); ++k) {
      extra_fits.push_back(surrogate::evaluate_fit(report.model, extra, {}, k));
      outputs.push_back(
          {{"name", report.model.output_names()[k]}, {"fit", surrogate::to_json(extra_fits[k])}});
    }
    const auto cls = surrogate::evaluate_classifier(report.model, extra);
    result["test_data"] = {{"file", opt.test_data},
                           {"fit", surrogate::to_json(extra_fits.front())},
                           {"classifier", surrogate::to_json(cls)},
                           {"outputs", outputs}};
    report.model.info()["metrics"]["test_data"] = result["test_data"];
  }
  report.model.save(opt.out);
  if (!opt.plot.empty()) plot_fit(report.model, d, opt.plot, report.test_rows);
  result["out"] = opt.out;
  if (opt.json) {
    print_json(result);
    return;
  }
  std::cout << "trained " << opt.trainer << " network "
            << report.model.info()["trainer"]["layers"].dump() << " on " << opt.data_file
            << ", wrote " << opt.out << "\n";
  if (opt.distill > 0) {
    const auto& teacher = report.model.info()["distillation"]["teacher"];
    std::cout << "  distilled: fitted to the data and to " << opt.distill
              << " patterns labelled by a committee of " << teacher["committee"].dump() << " x "
              << teacher["layers"].dump() << " (its classifier kept)\n";
  }
  std::cout << report.brief_report();
  if (!opt.test_data.empty()) {
    const auto& t = result["test_data"];
    std::printf(
        "  %s: %d stable patterns, log C: NMSE %.4g, r %.4g; C: NMSE %.4g, r %.4g; "
        "classifier: %d/%d unstable flagged, %d/%d stable wrongly flagged\n",
        opt.test_data.c_str(), t["fit"]["patterns"].get<int>(), t["fit"]["nmse_log"].get<double>(),
        t["fit"]["r_log"].get<double>(), t["fit"]["nmse"].get<double>(),
        t["fit"]["r"].get<double>(), t["classifier"]["unstable_flagged_unstable"].get<int>(),
        t["classifier"]["unstable"].get<int>(),
        t["classifier"]["stable_flagged_unstable"].get<int>(),
        t["classifier"]["stable"].get<int>());
    for (std::size_t k = 1; k < extra_fits.size(); ++k) {
      std::printf("  %s: %s: %zu patterns, NMSE %.4g, r %.4g\n", opt.test_data.c_str(),
                  report.model.output_names()[k].c_str(), extra_fits[k].count, extra_fits[k].nmse,
                  extra_fits[k].r);
    }
  }
}

}  // namespace

void add_train_command(CLI::App& app) {
  auto opt = std::make_shared<TrainCliOptions>();
  auto& t = opt->train;
  CLI::App* cmd = app.add_subcommand("train", "train the surrogate network on a data set");
  cmd->add_option("--data", opt->data_file, "data set CSV (from flextune dataset)")->required();
  cmd->add_option("--out", opt->out, "model JSON file to write")->required();
  cmd->add_option("--hidden", opt->hidden, "hidden layer sizes; the chapter's is 5,7")
      ->capture_default_str();
  cmd->add_option("--outputs", opt->outputs,
                  "metric columns to model beside the criterion, e.g. "
                  "settling_time_s,overshoot_percent, or all (every metric column of the data "
                  "set; from flextune dataset --metrics)");
  cmd->add_option("--trainer", opt->trainer, "scg or lm")
      ->check(CLI::IsMember(surrogate::trainer_names()))
      ->capture_default_str();
  cmd->add_option("--seed", t.seed, "seed (split and initial weights)")
      ->check(unsigned_in(std::numeric_limits<unsigned>::max()))
      ->capture_default_str();
  cmd->add_option("--restarts", t.restarts, "random initialisations, best on validation kept")
      ->check(integer())
      ->capture_default_str();
  cmd->add_option("--committee", t.committee,
                  "networks averaged, each early-stopped on its own fold (1: a single network)")
      ->check(integer())
      ->capture_default_str();
  cmd->add_option("--test-fraction", t.test_fraction, "fraction held out for the test report")
      ->check(finite_number())
      ->capture_default_str();
  cmd->add_option("--validation-fraction", t.validation_fraction,
                  "fraction of the rest for early stopping and restart choice")
      ->check(finite_number())
      ->capture_default_str();
  cmd->add_option("--max-iterations", t.max_iterations,
                  "iterations per restart (the classifier's too, at most 1000)")
      ->check(integer())
      ->capture_default_str();
  cmd->add_option("--max-patterns", t.max_patterns,
                  "refuse a data set with more patterns (training time grows with them)")
      ->check(unsigned_in(std::numeric_limits<std::size_t>::max()))
      ->capture_default_str();
  CLI::Option* patience = cmd->add_option("--patience", t.patience,
                                          "early stop after this many iterations without a "
                                          "better validation error")
                              ->check(integer())
                              ->capture_default_str();
  CLI::Option* lm_patience =
      cmd->add_option("--lm-patience", t.lm_patience, "the same for --trainer lm")
          ->check(integer())
          ->capture_default_str();
  cmd->add_option("--log-inputs", opt->log_inputs,
                  "inputs scaled as log(x + offset), name:offset,... or none")
      ->capture_default_str();
  cmd->add_option("--classifier-hidden", opt->classifier_hidden,
                  "hidden sizes of the feasibility classifier")
      ->capture_default_str();
  cmd->add_option("--classifier-decay", t.classifier_weight_decay,
                  "weight decay of the feasibility classifier")
      ->check(non_negative_number())
      ->capture_default_str();
  cmd->add_option("--output-margin", t.output_bound_margin,
                  "predictions of log C bounded to the training range widened by this "
                  "fraction of it (inf: unbounded)")
      ->capture_default_str();
  cmd->add_option("--threads", t.threads, "threads for the restarts (0: all cores)")
      ->check(unsigned_in(kMaxThreads))
      ->capture_default_str();
  cmd->add_option("--distill", opt->distill,
                  "fit the network asked for (--hidden, --committee) to the data and to this "
                  "many more patterns labelled by a committee of the default network trained "
                  "first on the same data (0: no distillation; docs/surrogate.md)")
      ->check(unsigned_in(200'000))
      ->capture_default_str();
  cmd->add_option("--test-data", opt->test_data,
                  "an independent data set to report the metrics on as well");
  cmd->add_option("--plot", opt->plot, "PNG/SVG of simulator vs network criterion per pattern");
  cmd->add_flag("--json", opt->json, "print the metrics as JSON");
  cmd->callback([opt, patience, lm_patience] {
    // An option without effect for the chosen trainer is refused, not ignored.
    if (opt->trainer == "lm" && patience->count() > 0) {
      throw std::invalid_argument("--patience applies to --trainer scg; use --lm-patience");
    }
    if (opt->trainer != "lm" && lm_patience->count() > 0) {
      throw std::invalid_argument("--lm-patience applies to --trainer lm only");
    }
    run_train(*opt);
  });
}

}  // namespace flextune::cli
