// The simulate command's numeric options act, and its trajectory CSV holds the run:
//  - --integrator cvode-bdf gives DESIGN §4's check value C(Kvc = 0) = 6.24308e-3 (to its
//    printed digits plus the 1e-6 relative accuracy the oracle promises);
//  - --rtol: a tighter tolerance costs more right-hand-side evaluations, a looser one
//    fewer, and the criterion moves by no more than the looser tolerance allows;
//  - --u-max 100 caps peak |u| at 100 V (the law asks for 251 V at t = 0) and changes the
//    criterion;
//  - --csv: the header, one row per 1 ms from 0 to 10 s, the first row the resting state
//    with u = Kp θref, each row's u equal to the law evaluated on that row's columns, and
//    y_tip = L θ + δ on every row, and the last row at t = 10 s near θref. The CSV is read here by
//    hand, not by io/csv.
// The CLI runs as a child process (its path from CMake); its JSON is parsed with nlohmann.
#include <nlohmann/json.hpp>

#include "check.hpp"

#include <sys/wait.h>
#include <unistd.h>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

constexpr double kPi = 3.14159265358979323846;

struct Run {
  int exit_code = -1;
  std::string out;
};

Run run(const std::string& args) {
  const std::string command = std::string(FLEXTUNE_CLI) + " " + args + " 2>&1";
  Run r;
  FILE* pipe = ::popen(command.c_str(), "r");
  if (!pipe) return r;
  char buf[4096];
  std::size_t got;
  while ((got = std::fread(buf, 1, sizeof buf, pipe)) > 0) r.out.append(buf, got);
  const int status = ::pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

nlohmann::json simulate_json(const std::string& args) {
  const Run r =
      run("simulate --theta-ref-deg 24 --payload-kg 0.5 --kp 600 --kd 400 --json " + args);
  CHECK(r.exit_code == 0);
  try {
    return nlohmann::json::parse(r.out);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "flextune simulate %s: not JSON (%s):\n%s\n", args.c_str(), e.what(),
                 r.out.c_str());
    return nlohmann::json::object({{"criterion", nullptr}});
  }
}

double number(const nlohmann::json& j, const char* key) {
  return j.contains(key) && j.at(key).is_number() ? j.at(key).get<double>() : std::nan("");
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, ',')) fields.push_back(field);
  return fields;
}

}  // namespace

int main() {
  const fs::path dir = fs::temp_directory_path() / ("flextune_cli_" + std::to_string(::getpid()));
  fs::create_directories(dir);

  // --integrator: BDF reproduces DESIGN §4's check value.
  {
    const nlohmann::json bdf = simulate_json("--kvc 0 --integrator cvode-bdf");
    const nlohmann::json erk = simulate_json("--kvc 0");  // the default, dop853
    const double c = number(bdf, "criterion");
    std::printf("cvode-bdf: C(0) = %.9g (%g RHS evaluations); dop853: %.9g (%g)\n", c,
                number(bdf, "rhs_evaluations"), number(erk, "criterion"),
                number(erk, "rhs_evaluations"));
    CHECK(bdf.value("integrator", "") == "cvode-bdf");
    CHECK(erk.value("integrator", "") == "dop853");
    CHECK_NEAR(c, 6.24308e-3, 1e-6, 0.5e-8);
    // Another method really ran: its cost differs.
    CHECK(number(bdf, "rhs_evaluations") != number(erk, "rhs_evaluations"));
  }

  // --rtol acts on the run.
  {
    const nlohmann::json base = simulate_json("--kvc 2e5");
    const nlohmann::json tight = simulate_json("--kvc 2e5 --rtol 1e-10");
    const nlohmann::json loose = simulate_json("--kvc 2e5 --rtol 1e-3");
    const double n_base = number(base, "rhs_evaluations"),
                 n_tight = number(tight, "rhs_evaluations"),
                 n_loose = number(loose, "rhs_evaluations");
    std::printf("--rtol 1e-3 / default 1e-5 / 1e-10: %g / %g / %g RHS evaluations\n", n_loose,
                n_base, n_tight);
    CHECK(n_tight > 1.5 * n_base);  // measured: see the printout
    CHECK(n_loose < 0.8 * n_base);  // dop853: measured 0.68 (its steps are set by stability)
    const double c = number(base, "criterion");
    CHECK_NEAR(number(tight, "criterion"), c, 1e-6, 0);
    CHECK_NEAR(number(loose, "criterion"), c, 1e-3, 0);
    CHECK(number(loose, "criterion") != c);  // a looser run is not the same run
  }

  // --u-max caps the command and changes the criterion.
  {
    const nlohmann::json free = simulate_json("--kvc 2e5");
    const nlohmann::json capped = simulate_json("--kvc 2e5 --u-max 100");
    std::printf("peak |u| %.6g V free, %.6g V with --u-max 100; criterion %.6g vs %.6g\n",
                number(free, "peak_abs_command_V"), number(capped, "peak_abs_command_V"),
                number(free, "criterion"), number(capped, "criterion"));
    // u(0) = Kp θref = 600 · 24π/180 = 251.327 V.
    CHECK_NEAR(number(free, "peak_abs_command_V"), 600 * 24 * kPi / 180, 1e-9, 0);
    CHECK_NEAR(number(capped, "peak_abs_command_V"), 100.0, 0, 1e-12);
    CHECK(capped.value("stable", false));
    const double c_free = number(free, "criterion"), c_capped = number(capped, "criterion");
    CHECK(std::fabs(c_capped - c_free) > 0.05 * c_free);
  }

  // --csv: the trajectory file.
  {
    const fs::path csv = dir / "trajectory.csv";
    const Run r = run("simulate --kvc 0,2e5 --csv " + csv.string());
    CHECK(r.exit_code == 0);
    std::ifstream in(csv);
    std::string line;
    std::getline(in, line);
    CHECK(line == "kvc,t_s,theta_deg,theta_dot_rad_s,delta_m,delta_dot_m_s,u_V,y_tip_m");
    std::vector<std::vector<double>> rows;
    while (std::getline(in, line)) {
      std::vector<double> row;
      for (const std::string& f : split(line)) row.push_back(std::strtod(f.c_str(), nullptr));
      CHECK(row.size() == 8);
      if (row.size() == 8) rows.push_back(row);
    }
    CHECK(rows.size() == 2 * 10001);
    const double theta_ref_rad = 24 * kPi / 180, length_m = 0.7;
    for (std::size_t run_index = 0; run_index < 2 && rows.size() == 2 * 10001; ++run_index) {
      const double kvc = run_index == 0 ? 0.0 : 2e5;
      const std::vector<double>* first = &rows[run_index * 10001];
      CHECK((*first)[0] == kvc);
      // At rest at θ = 0: every state zero, u = Kp θref.
      for (int c : {1, 2, 3, 4, 5, 7}) CHECK((*first)[c] == 0.0);
      CHECK_NEAR((*first)[6], 600 * theta_ref_rad, 1e-12, 0);
      int spacing_bad = 0, kvc_bad = 0, law_bad = 0, tip_bad = 0;
      for (std::size_t k = 0; k < 10001; ++k) {
        const std::vector<double>& row = rows[run_index * 10001 + k];
        if (std::fabs(row[1] - 1e-3 * static_cast<double>(k)) > 1e-12) ++spacing_bad;
        if (row[0] != kvc) ++kvc_bad;
        // u = Kp e + Kd ė + Kvc |δ| δ̇ from this row's columns (θ is in degrees).
        const double e = theta_ref_rad - row[2] * kPi / 180, e_dot = -row[3];
        const double u = 600 * e + 400 * e_dot + kvc * std::fabs(row[4]) * row[5];
        if (!flextune_test::near(row[6], u, 1e-9, 1e-9)) ++law_bad;
        // y_tip = L θ + δ, the column's definition.
        if (!flextune_test::near(row[7], length_m * row[2] * kPi / 180 + row[4], 1e-12, 1e-15)) {
          ++tip_bad;
        }
      }
      CHECK(spacing_bad == 0);
      CHECK(kvc_bad == 0);
      CHECK(law_bad == 0);
      CHECK(tip_bad == 0);
      const std::vector<double>& last = rows[run_index * 10001 + 10000];
      CHECK_NEAR(last[1], 10.0, 0, 1e-12);
      std::printf("Kvc %g: theta(10 s) = %.6f deg, y_tip(10 s) = %.6f m\n", kvc, last[2], last[7]);
      CHECK_NEAR(last[2], 24.0, 0, 0.05);  // measured: the final error is 1e-3 deg or less
    }
  }
  fs::remove_all(dir);
  return flextune_test::report();
}
