// Plots through gnuplot: the caller gives data blocks and the plot commands; this writes
// them to a temporary folder, runs gnuplot with a terminal chosen from the output's
// extension (.png: pngcairo, .svg: svg), and renames the result into place atomically.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace flextune::io {

/// A named inline data block for gnuplot ($name << EOD … EOD), one row per line.
struct PlotData {
  std::string name;  ///< referenced in the script as $name
  std::vector<std::vector<double>> rows;
};

struct PlotRequest {
  std::filesystem::path output;  ///< .png or .svg
  int width_px = 1000;
  int height_px = 800;
  std::vector<PlotData> data;
  std::string script;  ///< gnuplot commands after the terminal and output are set
};

/// Checked before any work, so a bad --plot fails fast: std::invalid_argument for an
/// extension other than .png/.svg, then io::check_writable(output, what) (a missing or
/// unwritable folder, ...). render_plot checks this first, then throws
/// std::runtime_error if gnuplot fails.
void check_plot_path(const std::filesystem::path& output, const std::string& what = "plot file");
void render_plot(const PlotRequest& request);

/// Quotes a string for a gnuplot script ('…' with embedded quotes doubled).
std::string gnuplot_quote(const std::string& text);

}  // namespace flextune::io
