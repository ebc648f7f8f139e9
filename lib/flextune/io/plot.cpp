#include <flextune/io/atomic_file.hpp>
#include <flextune/io/csv.hpp>
#include <flextune/io/plot.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <stdexcept>

namespace flextune::io {

void check_plot_path(const std::filesystem::path& output, const std::string& what) {
  const std::string ext = output.extension().string();
  if (ext != ".png" && ext != ".svg") {
    throw std::invalid_argument("plot file " + output.string() +
                                ": extension must be .png or .svg");
  }
  check_writable(output, what);
}

std::string gnuplot_quote(const std::string& text) {
  std::string out = "'";
  for (char c : text) out += (c == '\'') ? std::string("''") : std::string(1, c);
  return out + "'";
}

void render_plot(const PlotRequest& request) {
  check_plot_path(request.output);
  const bool png = request.output.extension() == ".png";
  std::string tmpl = (std::filesystem::temp_directory_path() / "flextune-plot-XXXXXX").string();
  if (mkdtemp(tmpl.data()) == nullptr) throw std::runtime_error("cannot create a temporary folder");
  const std::filesystem::path dir = tmpl;
  const std::filesystem::path image = dir / (png ? "plot.png" : "plot.svg");
  const std::filesystem::path script_path = dir / "plot.gp";

  std::string script;
  script += png ? "set terminal pngcairo noenhanced size " : "set terminal svg noenhanced size ";
  script += std::to_string(request.width_px) + "," + std::to_string(request.height_px) + "\n";
  script += "set output " + gnuplot_quote(image.string()) + "\n";
  for (const PlotData& d : request.data) {
    script += "$" + d.name + " << EOD\n";
    for (const auto& row : d.rows) {
      for (std::size_t i = 0; i < row.size(); ++i) {
        if (i > 0) script += ' ';
        script += format_number(row[i]);
      }
      script += '\n';
    }
    script += "EOD\n";
  }
  script += request.script + "\nunset output\n";
  write_file_atomically(script_path, script);

  const std::string command = "gnuplot " + gnuplot_quote(script_path.string()) + " 2>" +
                              gnuplot_quote((dir / "gnuplot.err").string());
  const int status = std::system(command.c_str());
  std::string error;
  if (status != 0) {
    std::string detail;
    try {
      detail = read_file(dir / "gnuplot.err");
    } catch (...) {
    }
    error = "gnuplot failed (is gnuplot installed? scripts/setup.sh installs it)" +
            (detail.empty() ? std::string() : ": " + detail);
  } else {
    // Copy into place through the atomic writer (the temp folder may be on another
    // file system, where a plain rename would fail).
    write_file_atomically(request.output, read_file(image));
  }
  std::error_code ignored;
  std::filesystem::remove_all(dir, ignored);
  if (!error.empty()) throw std::runtime_error(error);
}

}  // namespace flextune::io
