// flextune adaptive: the adaptive PID (DESIGN §7) on a linear MIMO plant from JSON files.
#include "cli_common.hpp"
#include "commands.hpp"

#include <flextune/adaptive/adaptive_pid.hpp>
#include <flextune/adaptive/assumptions.hpp>
#include <flextune/adaptive/files.hpp>
#include <flextune/io/atomic_file.hpp>
#include <flextune/io/csv.hpp>
#include <flextune/io/plot.hpp>

#include <algorithm>
#include <cstdio>
#include <memory>
#include <sstream>

namespace flextune::cli {
namespace {

struct AdaptiveCliOptions {
  std::string plant_path, reference_path, gains_path, case_name;
  double t_final_s = 100.0;
  double sample_interval_s = 0.01;
  std::string integrator = "cvode-adams";
  std::string csv_path, plot_path;
  bool json = false;
};

std::string indexed(const char* name, int i) {
  return std::string(name) + std::to_string(i + 1);
}

io::CsvTable trajectory_table(const adaptive::AdaptiveResult& r, int m) {
  io::CsvTable table;
  table.header.push_back("t_s");
  for (const char* name : {"y", "y_M", "e_y", "e_y_dot", "u"}) {
    for (int i = 0; i < m; ++i) table.header.push_back(indexed(name, i));
  }
  for (const char* name : adaptive::kGainNames) table.header.push_back(std::string("norm_") + name);
  const auto& tr = r.trajectory;
  for (std::size_t k = 0; k < tr.size(); ++k) {
    std::vector<std::string> row{io::format_number(tr.t_s[k])};
    for (const auto* series : {&tr.y, &tr.y_M, &tr.e_y, &tr.e_y_dot, &tr.u}) {
      for (int i = 0; i < m; ++i) row.push_back(io::format_number((*series)[k](i)));
    }
    for (double v : tr.gains[k].norms()) row.push_back(io::format_number(v));
    table.rows.push_back(std::move(row));
  }
  table.comments.push_back(" flextune adaptive: case " + adaptive::case_name(r.control_case) +
                           ", " + (r.stable ? "stable" : "unstable: " + r.reason));
  return table;
}

void plot_run(const adaptive::AdaptiveResult& r, int m, const std::string& path,
              const std::string& title) {
  io::PlotRequest request;
  request.output = path;
  request.height_px = 1100;
  const auto& tr = r.trajectory;
  // At most ~4000 points per curve: enough for the eye, small enough for gnuplot.
  const std::size_t stride = std::max<std::size_t>(1, tr.size() / 4000);
  io::PlotData data{"run", {}};
  for (std::size_t k = 0; k < tr.size(); k += stride) {
    std::vector<double> row{tr.t_s[k]};
    for (const auto* series : {&tr.y, &tr.y_M, &tr.e_y}) {
      for (int i = 0; i < m; ++i) row.push_back((*series)[k](i));
    }
    for (double v : tr.gains[k].norms()) row.push_back(v);
    data.rows.push_back(std::move(row));
  }
  request.data.push_back(std::move(data));
  std::ostringstream s;
  s << "set multiplot layout 3,1 title " << io::gnuplot_quote(title) << "\n"
    << "set grid\nset key outside right\nset xlabel 't (s)'\n";
  s << "set ylabel 'output'\nplot ";
  for (int i = 0; i < m; ++i) {
    s << (i ? ", " : "") << "$run using 1:" << 2 + i << " with lines lw 2 title 'y" << i + 1
      << "', $run using 1:" << 2 + m + i << " with lines dt 2 lw 2 title 'y_M" << i + 1 << "'";
  }
  s << "\nset ylabel 'e_y = y_M - y'\nplot ";
  for (int i = 0; i < m; ++i) {
    s << (i ? ", " : "") << "$run using 1:" << 2 + 2 * m + i << " with lines lw 2 title 'e_y"
      << i + 1 << "'";
  }
  s << "\nset ylabel 'gain norm (Frobenius)'\nplot ";
  const int gains = r.control_case == adaptive::ControlCase::A ? 4 : 3;
  for (int g = 0, shown = 0; g < 4; ++g) {
    if (gains == 3 && g == 1) continue;  // Case B has no K_D1
    s << (shown++ ? ", " : "") << "$run using 1:" << 2 + 3 * m + g << " with lines lw 2 title '"
      << adaptive::kGainNames[g] << "'";
  }
  s << "\nunset multiplot\n";
  request.script = s.str();
  io::render_plot(request);
}

int run_adaptive(const AdaptiveCliOptions& o) {
  io::check_outputs(
      {{"--csv", o.csv_path}, {"--plot", o.plot_path}},
      {{"--plant", o.plant_path}, {"--reference", o.reference_path}, {"--gains", o.gains_path}});
  if (!o.plot_path.empty()) io::check_plot_path(o.plot_path);
  const adaptive::LinearPlant plant = adaptive::read_plant_file(o.plant_path);
  const adaptive::ReferenceModel reference = adaptive::read_reference_file(o.reference_path);
  adaptive::AdaptiveGains gains;
  if (!o.gains_path.empty()) gains = adaptive::read_gains_file(o.gains_path);
  const int m = plant.outputs();
  try {
    reference.validate(m);
    gains = gains.resolved(m);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(
        (o.gains_path.empty() ? o.reference_path : o.gains_path + " / " + o.reference_path) + ": " +
        e.what());
  }

  adaptive::AdaptiveOptions options;
  try {  // fails early, naming the file
    if (!o.case_name.empty()) {
      options.forced_case = adaptive::parse_case(o.case_name);
      adaptive::check_forced_case(plant, *options.forced_case);
    } else {
      (void)adaptive::case_from_plant(plant);
    }
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(o.plant_path + ": " + e.what());
  }
  options.t_final_s = o.t_final_s;
  options.sample_interval_s = o.sample_interval_s;
  options.integrator.method = ode::parse_method(o.integrator);
  options.validate();  // before the checker, naming the options in the message
  const adaptive::AssumptionReport check = adaptive::check_assumptions(plant, reference);
  const adaptive::AdaptiveResult r = adaptive::simulate_adaptive(plant, reference, gains, options);

  if (!o.csv_path.empty()) {
    io::write_file_atomically(o.csv_path, io::format_csv(trajectory_table(r, m)));
  }
  if (!o.plot_path.empty()) {
    plot_run(r, m, o.plot_path,
             "adaptive PID, case " + adaptive::case_name(r.control_case) + ": " + o.plant_path);
  }

  if (o.json) {
    nlohmann::json norms;
    for (int g = 0; g < 4; ++g) {
      if (r.control_case == adaptive::ControlCase::B && g == 1) continue;
      norms[adaptive::kGainNames[g]] = r.final_gain_norms[g];
    }
    nlohmann::json max_norms;
    for (int g = 0; g < 4; ++g) max_norms[adaptive::kGainNames[g]] = r.max_gain_norms[g];
    std::vector<double> per_output(r.max_abs_error_last_10pct_per_output.data(),
                                   r.max_abs_error_last_10pct_per_output.data() + m);
    nlohmann::json out = {
        {"case", adaptive::case_name(r.control_case)},
        {"case_forced", r.case_forced},
        {"stable", r.stable},
        {"reason", r.reason},
        {"t_final_s", o.t_final_s},
        {"t_end_s", r.t_end_s},
        {"max_abs_error", r.max_abs_error},
        {"max_abs_error_last_10pct", r.max_abs_error_last_10pct},
        {"max_abs_error_last_10pct_per_output", per_output},
        {"final_gain_norms", norms},
        {"max_gain_norms", max_norms},
        {"assumptions", check.verdicts_json()},
        {"integrator", ode::method_name(options.integrator.method)},
        {"steps", r.steps},
        {"rhs_evaluations", r.rhs_evaluations},
        {"wall_time_s", r.wall_time_s},
    };
    print_json(out);
  } else {
    std::printf("checker: %s\n", check.BriefReport().c_str());
    std::printf("%s\n", r.BriefReport().c_str());
  }
  if (!r.stable) {
    std::fprintf(stderr, "flextune: the adaptive loop is unstable: %s\n", r.reason.c_str());
    return 3;
  }
  return 0;
}

}  // namespace

void add_adaptive_command(CLI::App& app) {
  auto options = std::make_shared<AdaptiveCliOptions>();
  CLI::App* cmd = app.add_subcommand(
      "adaptive", "simulate the adaptive PID (DESIGN 7) on a linear MIMO plant from JSON files");
  cmd->add_option("--plant", options->plant_path,
                  "JSON file with the plant {A, B, C, d_i, d_o, x0}")
      ->required();
  cmd->add_option("--reference", options->reference_path,
                  "JSON file with the reference model {A_M, B_M, C_M, u_M, x_M0}")
      ->required();
  cmd->add_option(
      "--gains", options->gains_path,
      "JSON file with the gains {gamma_I, H1, H2, K_P0, Gamma_P1, Gamma_D1, Gamma_P2, Gamma_D2}; "
      "default: gamma_I 2, H1 4, H2 2, K_P0 I, Gammas 20");
  cmd->add_option("--case", options->case_name, "force case A or B (default: from CB)")
      ->check(CLI::IsMember({"A", "B", "a", "b"}));
  cmd->add_option("--t-final", options->t_final_s, "simulated time (s)")
      ->check(positive_number())
      ->capture_default_str();
  cmd->add_option("--sample-interval", options->sample_interval_s,
                  "sampling of the recorded signals and error maxima (s); at most " +
                      std::to_string(adaptive::AdaptiveOptions{}.max_samples) + " samples per run")
      ->check(positive_number())
      ->capture_default_str();
  cmd->add_option("--integrator", options->integrator, "cvode-adams, cvode-bdf or arkode-erk")
      ->capture_default_str();
  cmd->add_option("--csv", options->csv_path, "write the sampled signals to CSV");
  cmd->add_option("--plot", options->plot_path, "plot y, y_M, e_y and the gains (.png or .svg)");
  cmd->add_flag("--json", options->json, "print one JSON object on stdout");
  cmd->callback([options] {
    const int code = run_adaptive(*options);
    if (code != 0) throw CLI::RuntimeError(code);
  });
}

}  // namespace flextune::cli
