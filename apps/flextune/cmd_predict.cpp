// flextune predict: the surrogate's criterion, its other outputs (metrics) and feasibility
// for a CSV of cases.
#include "cli_common.hpp"
#include "commands.hpp"

#include <flextune/io/atomic_file.hpp>
#include <flextune/io/csv.hpp>
#include <flextune/surrogate/model.hpp>

#include <iostream>
#include <memory>
#include <stdexcept>

namespace flextune::cli {

namespace {

struct PredictOptions {
  std::string model_file, input, out;
  bool allow_extrapolation = false;
  bool json = false;
};

void run_predict(const PredictOptions& opt) {
  io::check_outputs({{"--out", opt.out}}, {{"--model", opt.model_file}, {"--input", opt.input}});
  const surrogate::Model model = surrogate::Model::load(opt.model_file);
  io::CsvTable table = io::read_csv(opt.input);
  if (table.rows.empty()) throw std::invalid_argument(opt.input + ": no rows to predict");
  std::vector<std::size_t> cols;
  for (const auto& name : model.input_names()) cols.push_back(table.column(name));
  // Each output k > 0 (a metric) as <name>_predicted after the stability columns.
  std::vector<std::string> added = {"criterion_predicted", "stable_predicted",
                                    "stable_probability"};
  const std::vector<std::string>& outputs = model.output_names();
  for (std::size_t k = 1; k < outputs.size(); ++k) added.push_back(outputs[k] + "_predicted");
  if (opt.allow_extrapolation) added.push_back("outside_domain");
  for (const auto& name : added) {
    if (table.has_column(name)) {
      throw std::invalid_argument(opt.input + ": already has a column '" + name + "'");
    }
  }
  std::vector<double> x(cols.size()), y(outputs.size());
  nlohmann::json rows = nlohmann::json::array();
  for (std::size_t r = 0; r < table.rows.size(); ++r) {
    for (std::size_t k = 0; k < cols.size(); ++k) x[k] = table.number(r, cols[k]);
    std::string why;
    const bool inside = model.in_domain(x.data(), &why);
    if (!inside && !opt.allow_extrapolation) {
      throw std::invalid_argument(opt.input + ": line " + std::to_string(r + 2) + ": " + why +
                                  " (use --allow-extrapolation to predict anyway)");
    }
    const auto extrapolation = opt.allow_extrapolation ? surrogate::Extrapolation::allow
                                                       : surrogate::Extrapolation::refuse;
    const double p = model.stable_probability(x.data(), extrapolation);
    for (std::size_t k = 0; k < outputs.size(); ++k) {
      y[k] = model.predict_output(k, x.data(), nullptr, extrapolation);
    }
    // The columns in `added` order: criterion, the stability pair, then the metrics.
    auto& row = table.rows[r];
    row.push_back(io::format_number(y[0]));
    row.push_back(p >= 0.5 ? "1" : "0");
    row.push_back(io::format_number(p));
    for (std::size_t k = 1; k < outputs.size(); ++k) row.push_back(io::format_number(y[k]));
    if (opt.allow_extrapolation) row.push_back(inside ? "0" : "1");
    nlohmann::json predicted = nlohmann::json::object();
    for (std::size_t k = 0; k < outputs.size(); ++k) predicted[outputs[k]] = y[k];
    nlohmann::json inputs = nlohmann::json::object();
    for (std::size_t k = 0; k < cols.size(); ++k) inputs[model.input_names()[k]] = x[k];
    nlohmann::json j = {{"line", r + 2},
                        {"inputs", inputs},
                        {"predicted", predicted},
                        {"stable_predicted", p >= 0.5},
                        {"stable_probability", p}};
    if (opt.allow_extrapolation) j["outside_domain"] = !inside;
    rows.push_back(std::move(j));
  }
  table.header.insert(table.header.end(), added.begin(), added.end());
  table.comments.clear();
  const std::string text = io::format_csv(table);
  if (!opt.out.empty()) io::write_file_atomically(opt.out, text);
  if (opt.json) {
    print_json({{"model", opt.model_file}, {"outputs", outputs}, {"rows", rows}});
  } else if (opt.out.empty()) {
    std::cout << text;
  }
}

}  // namespace

void add_predict_command(CLI::App& app) {
  auto opt = std::make_shared<PredictOptions>();
  CLI::App* cmd = app.add_subcommand(
      "predict", "predict the criterion, the model's metrics and stability with a trained model");
  cmd->add_option("--model", opt->model_file, "model JSON file (from flextune train)")->required();
  cmd->add_option("--input", opt->input,
                  "CSV with columns theta_ref_deg,payload_kg,kp,kd,kvc (others are copied)")
      ->required();
  cmd->add_option("--out", opt->out, "CSV to write (default: standard output)");
  cmd->add_flag("--allow-extrapolation", opt->allow_extrapolation,
                "predict outside the model's domain too, flagged in column outside_domain");
  cmd->add_flag("--json", opt->json,
                "print the predictions as JSON (per row: inputs, each output by name, "
                "stability) instead of CSV on standard output (--out still writes the CSV)");
  cmd->callback([opt] { run_predict(*opt); });
}

}  // namespace flextune::cli
