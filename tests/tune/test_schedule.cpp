// The gain schedule without tuning (tune/schedule.hpp): grids and their refusals, the
// interpolation (exact at the grid points, exact for a bilinear function between them,
// refusing outside the grid and where an infeasible point has weight), and the schedule
// file's refusals, each naming key, value and rule.
#include <flextune/io/csv.hpp>
#include <flextune/tune/schedule.hpp>

#include "check.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <random>

using namespace flextune;
using tune::GridAxis;
using tune::Schedule;
using tune::ScheduleGrid;

namespace {

ScheduleGrid grid_5x6() {
  return tune::parse_grid_items({"theta_ref_deg=5:25:5", "payload_kg=0.25:0.5:0.05"}, "--grid");
}

// kp, kd bilinear in (θ, M) with every term present; kvc bilinear in `kvc_coordinate`.
double kp_of(double t, double m) {
  return 310.5 + 7.25 * t - 150.125 * m + 3.5 * t * m;
}
double kd_of(double t, double m) {
  return 120.75 - 1.5 * t + 80.5 * m - 0.75 * t * m;
}
double kvc_coordinate(double t, double m) {
  return 11.5 + 0.0625 * t + 1.25 * m - 0.03 * t * m;
}

// A schedule over grid_5x6 whose gains are the functions above at the grid points, Kvc
// from the coordinate by `mode`'s inverse; every point feasible.
Schedule bilinear_schedule(tune::KvcInterpolation mode) {
  Schedule s;
  s.grid = grid_5x6();
  s.tuned_gains = {"kp", "kd", "kvc"};
  s.kvc_interpolation = mode;
  s.study = nlohmann::json::object();
  s.strategy = "oracle";
  s.refinement = "every-point";
  for (double t : s.grid.theta_ref_deg.points()) {
    for (double m : s.grid.payload_kg.points()) {
      tune::SchedulePoint p;
      p.theta_ref_deg = t;
      p.payload_kg = m;
      const double y = kvc_coordinate(t, m);
      const double kvc = mode == tune::KvcInterpolation::linear
                             ? 1e4 * y
                             : std::exp(y) - tune::kScheduleKvcLogOffset;
      p.gains = {kp_of(t, m), kd_of(t, m), kvc};
      p.objective_oracle = 1e-4 * (1 + t * m);
      p.objective_surrogate = NAN;
      p.feasible = p.stable = p.settled = true;
      p.requirements = {{"overshoot_percent", 2.0, 1.5, NAN, 0.5, true}};
      p.oracle_evaluations = 17;
      p.strategy = "oracle";
      s.points.push_back(p);
    }
  }
  s.validate("bilinear schedule");
  return s;
}

}  // namespace

int main() {
  // --- Grid axes: points, stop included exactly.
  {
    const GridAxis a = GridAxis::parse("payload_kg", "0.25:0.5:0.05", "--grid");
    const std::vector<double> p = a.points();
    CHECK(p.size() == 6);
    CHECK(p.front() == 0.25 && p.back() == 0.5);  // the last point is the stop itself
    CHECK_NEAR(p[3], 0.4, 1e-15, 0);
    // 0 + 3 * 0.1 is 0.30000000000000004: the last point is set to the stop, not computed.
    CHECK(0 + 3 * 0.1 != 0.3);
    CHECK(GridAxis::parse("payload_kg", "0:0.3:0.1", "--grid").points().back() == 0.3);
    const GridAxis one = GridAxis::parse("theta_ref_deg", "20:20:1", "--grid");
    CHECK(one.points() == std::vector<double>{20});
    CHECK(GridAxis::parse("theta_ref_deg", "+5:25:5", "x").text() == "5:25:5");
  }
  // --- Bad grids, each refused naming axis, value and rule.
  {
    const auto axis = [](const std::string& text) {
      return GridAxis::parse("theta_ref_deg", text, "--grid");
    };
    CHECK_THROWS_WITH(axis("5:25:0"), "--grid theta_ref_deg = 5:25:0: the step must be > 0");
    CHECK_THROWS_WITH(axis("5:25:-5"), "the step must be > 0");
    CHECK_THROWS_WITH(axis("25:5:5"), "theta_ref_deg = 25:5:5: the stop must be >= the start");
    CHECK_THROWS_WITH(axis("5:24:5"),
                      "5:24:5: the stop must be the start plus a whole number of steps (3.8 "
                      "steps here)");
    CHECK_THROWS_WITH(axis("5:nan:5"), "start, stop and step must be finite");
    CHECK_THROWS_WITH(axis("5:inf:5"), "start, stop and step must be finite");
    CHECK_THROWS_WITH(axis("5:25"), "theta_ref_deg = '5:25': must be start:stop:step");
    CHECK_THROWS_WITH(axis("5:25:5:"), "must be start:stop:step");
    CHECK_THROWS_WITH(axis("5:x:5"), "must be start:stop:step");
    CHECK_THROWS_WITH(axis("0:3000:1"), "3001 points; a schedule has at most 2500");
    // The product is capped too: 60 x 60 points, each axis fine alone.
    CHECK_THROWS_WITH(
        tune::parse_grid_items({"theta_ref_deg=1:60:1", "payload_kg=0:5.9:0.1"}, "--grid"),
        "--grid: 60 x 60 = 3600 points; a schedule has at most 2500");
    // Every point must be a step the tuner accepts, and a payload >= 0.
    CHECK_THROWS_WITH(
        tune::parse_grid_items({"theta_ref_deg=-5:5:5", "payload_kg=0.3:0.4:0.1"}, "--grid"),
        "--grid theta_ref_deg = -5:5:5: the point 0 is no step the tuner accepts");
    CHECK_THROWS_WITH(
        tune::parse_grid_items({"theta_ref_deg=5:400:5", "payload_kg=0.3:0.4:0.1"}, "--grid"),
        "the point 365 is no step");
    CHECK_THROWS_WITH(
        tune::parse_grid_items({"theta_ref_deg=5:25:5", "payload_kg=-0.1:0.4:0.1"}, "--grid"),
        "payload_kg = -0.1:0.4:0.1: the payload must be >= 0 at every point");
    CHECK_THROWS_WITH(
        tune::parse_grid_items({"theta_ref_deg=5:25:5"}, "--grid"),
        "give both axes, theta_ref_deg=start:stop:step and payload_kg=start:stop:step "
        "(missing payload_kg)");
    CHECK_THROWS_WITH(
        tune::parse_grid_items({"theta_ref_deg=5:25:5", "theta_ref_deg=5:25:5"}, "--grid"),
        "--grid: theta_ref_deg given twice");
    CHECK_THROWS_WITH(tune::parse_grid_items({"kp=300:800:100"}, "--grid"),
                      "--grid: 'kp=300:800:100' is not theta_ref_deg=start:stop:step");
    // The study key's form.
    const nlohmann::json good = {{"theta_ref_deg", "5:25:5"}, {"payload_kg", "0.25:0.5:0.05"}};
    CHECK(tune::parse_schedule_grid(good, "schedule").size() == 30);
    CHECK_THROWS_WITH(tune::parse_schedule_grid({{"theta_ref_deg", "5:25:5"}}, "schedule"),
                      "schedule: missing 'payload_kg'");
    nlohmann::json bad = good;
    bad["payload_kg"] = 0.3;
    CHECK_THROWS_WITH(tune::parse_schedule_grid(bad, "schedule"),
                      "schedule.payload_kg must be a string \"start:stop:step\", not 0.3");
    bad = good;
    bad["kp"] = "300:800:100";
    CHECK_THROWS_WITH(tune::parse_schedule_grid(bad, "schedule"),
                      "schedule: unknown key 'kp' (expected theta_ref_deg, payload_kg)");
    CHECK_THROWS_WITH(tune::parse_schedule_grid("5:25:5", "schedule"),
                      "schedule must be an object");
  }

  for (const auto mode : {tune::KvcInterpolation::linear, tune::KvcInterpolation::log_offset}) {
    const Schedule s = bilinear_schedule(mode);
    const std::string mode_name(tune::kvc_interpolation_name(mode));
    std::printf("Kvc interpolated %s\n", mode_name.c_str());
    // --- Exact at the grid points: the stored values, bit for bit (in log(Kvc + 2e4) the
    // round trip through log and exp would not be).
    for (const tune::SchedulePoint& p : s.points) {
      const tune::ScheduleEvaluation e = s.evaluate(p.theta_ref_deg, p.payload_kg);
      CHECK(e.corners.size() == 1);
      for (std::size_t k = 0; k < 3; ++k) CHECK(e.gains[k] == p.gains[k]);
    }
    // The same with Kvc values of no special form (the ones above come from exp, which
    // log and exp may happen to round-trip): seeded, uniform in [0, 1e6].
    {
      Schedule arbitrary = s;
      std::mt19937 rng(7);
      std::uniform_real_distribution<double> kvc(0, 1e6);
      for (tune::SchedulePoint& p : arbitrary.points) p.gains[2] = kvc(rng);
      int inexact = 0;
      for (const tune::SchedulePoint& p : arbitrary.points) {
        inexact += arbitrary.evaluate(p.theta_ref_deg, p.payload_kg).gain("kvc") != p.gains[2];
      }
      CHECK(inexact == 0);
    }
    // --- Exact for a bilinear function between them (to rounding), at seeded random tasks,
    // on cell edges and at the grid's far corner.
    const unsigned seed = 20261214;
    std::printf("seed %u\n", seed);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> theta(5, 25), payload(0.25, 0.5);
    std::vector<std::pair<double, double>> tasks = {{17, 0.33}, {15, 0.41}, {12.5, 0.35}};
    for (int k = 0; k < 200; ++k) tasks.push_back({theta(rng), payload(rng)});
    for (const auto& [t, m] : tasks) {
      const tune::ScheduleEvaluation e = s.evaluate(t, m);
      CHECK_NEAR(e.gain("kp"), kp_of(t, m), 1e-13, 0);
      CHECK_NEAR(e.gain("kd"), kd_of(t, m), 1e-13, 0);
      const double kvc = mode == tune::KvcInterpolation::linear
                             ? 1e4 * kvc_coordinate(t, m)
                             : std::exp(kvc_coordinate(t, m)) - tune::kScheduleKvcLogOffset;
      CHECK_NEAR(e.gain("kvc"), kvc, 1e-12, 0);
      double weights = 0;
      for (const auto& c : e.corners) weights += c.weight;
      CHECK_NEAR(weights, 1.0, 1e-15, 0);
    }
    // The same on a cell edge (θ on a grid line): two corners, the two on that line.
    const tune::ScheduleEvaluation edge = s.evaluate(15, 0.33);
    CHECK(edge.corners.size() == 2);
    CHECK(edge.corners[0].theta_ref_deg == 15 && edge.corners[1].theta_ref_deg == 15);
    CHECK_NEAR(edge.gain("kp"), kp_of(15, 0.33), 1e-13, 0);
  }

  // --- Outside the grid: refused, naming the variable, value and the grid's range.
  {
    const Schedule s = bilinear_schedule(tune::KvcInterpolation::linear);
    CHECK_THROWS_WITH(s.evaluate(25.1, 0.3),
                      "theta_ref_deg = 25.1 is outside the schedule's grid [5, 25]");
    CHECK_THROWS_WITH(s.evaluate(4.99, 0.3), "theta_ref_deg = 4.99 is outside");
    CHECK_THROWS_WITH(s.evaluate(10, 0.2),
                      "payload_kg = 0.2 is outside the schedule's grid [0.25, 0.5]");
    CHECK_THROWS_WITH(s.evaluate(10, 0.51), "payload_kg = 0.51 is outside");
    CHECK_THROWS_WITH(s.evaluate(NAN, 0.3), "theta_ref_deg = nan: must be finite");
    CHECK(s.evaluate(25, 0.5).gains[0] == s.points.back().gains[0]);  // the far corner is in
  }

  // --- An infeasible grid point: refused where it has weight, not elsewhere.
  {
    Schedule s = bilinear_schedule(tune::KvcInterpolation::linear);
    const std::vector<double> mt = s.grid.payload_kg.points();  // the grid's own values
    const std::size_t bad = 2 * 6 + 1;                          // θ 15, Mt mt[1] = 0.3
    s.points[bad].feasible = false;
    s.points[bad].settled = false;
    const char* named = "the grid point theta_ref_deg 15, payload_kg 0.3";
    CHECK_THROWS_WITH(s.evaluate(15, mt[1]), named);
    CHECK_THROWS_WITH(s.evaluate(17, 0.33), named);
    CHECK_THROWS_WITH(s.evaluate(12, 0.27), named);
    CHECK_THROWS_WITH(s.evaluate(15, 0.32), named);  // on its grid line
    CHECK_THROWS(s.evaluate(17, 0.33), tune::ScheduleInfeasible);
    // Weight zero: on the neighbouring grid lines, and in the cells beside, it is not used.
    CHECK_NEAR(s.evaluate(17, mt[2]).gain("kp"), kp_of(17, mt[2]), 1e-13, 0);
    CHECK_NEAR(s.evaluate(20, 0.28).gain("kp"), kp_of(20, 0.28), 1e-13, 0);
    CHECK_NEAR(s.evaluate(22, 0.45).gain("kp"), kp_of(22, 0.45), 1e-13, 0);
    CHECK_NEAR(s.evaluate(7, 0.28).gain("kp"), kp_of(7, 0.28), 1e-13, 0);
  }

  // --- The file: the JSON written loads into the same schedule (the interpolation agrees
  // at an off-grid task), and each damaged copy is refused naming key, value and rule.
  {
    const Schedule s = bilinear_schedule(tune::KvcInterpolation::log_offset);
    const nlohmann::json j = s.to_json();
    CHECK(j["format"] == "flextune-schedule" && j["format_version"] == 1);
    CHECK(j["points"].size() == 30 && j["feasible_points"] == 30);
    CHECK(j["points"][7]["gains"]["kp"] == kp_of(10, 0.3));  // θ-major: point 7 is (10, 0.3)
    CHECK(j["points"][7]["requirements"]["overshoot_percent"]["margin"] == 0.5);
    CHECK(j["points"][0]["objective_surrogate"].is_null());
    const Schedule back = Schedule::from_json(j, "s.json");
    CHECK(back.kvc_interpolation == tune::KvcInterpolation::log_offset);
    CHECK(back.evaluate(17, 0.33).gain("kvc") == s.evaluate(17, 0.33).gain("kvc"));
    CHECK(std::isnan(back.points[0].objective_surrogate));

    const auto refused = [&](const std::function<void(nlohmann::json&)>& damage,
                             const std::string& message) {
      nlohmann::json copy = j;
      damage(copy);
      CHECK_THROWS_WITH(Schedule::from_json(copy, "s.json"), "s.json: " + message);
    };
    refused([](auto& c) { c["format"] = "flextune-surrogate"; },
            "format = \"flextune-surrogate\": not a schedule file");
    refused([](auto& c) { c["format_version"] = 2; }, "format_version = 2: this flextune reads 1");
    refused([](auto& c) { c["colour"] = "red"; }, "unknown key 'colour'");
    refused([](auto& c) { c.erase("points"); }, "missing 'points'");
    refused([](auto& c) { c["grid"]["payload_kg"]["step"] = 0; },
            "grid payload_kg = 0.25:0.5:0: the step must be > 0");
    refused([](auto& c) { c["grid"]["theta_ref_deg"]["points"][2] = 16; },
            "grid.theta_ref_deg.points[2] = 16: the axis 5:25:5 has 15 there");
    refused([](auto& c) { c["points"].erase(c["points"].size() - 1); },
            "29 points for a grid of 5 x 6 = 30");
    refused([](auto& c) { c["points"][3]["payload_kg"] = 0.45; },
            "points[3] is at theta_ref_deg 5, payload_kg 0.45: the grid's point 3 "
            "(theta_ref_deg-major) is 5, 0.4");
    refused([](auto& c) { c["points"][4]["gains"]["kvc"] = "1e5"; },
            "points[4].gains.kvc = \"1e5\": must be a number");
    refused([](auto& c) { c["points"][4]["gains"].erase("kd"); }, "points[4].gains: missing 'kd'");
    refused([](auto& c) { c["points"][4]["gains"]["kvc"] = 1e12; },
            "points[4].gains.kvc = 1e+12: |value| must be <= 1000000000");
    refused(
        [](auto& c) { c["points"][4]["gains"]["kvc"] = -3e4; },
        "points[4].gains.kvc = -30000: the interpolation in log(kvc + 20000) needs kvc > -20000");
    refused([](auto& c) { c["points"][5]["feasible"] = "yes"; },
            "points[5].feasible = \"yes\": must be true or false");
    refused([](auto& c) { c["points"][5]["requirements"]["overshoot_percent"]["holds"] = false; },
            "points[5].requirements.overshoot_percent.holds = false at a point marked feasible");
    refused(
        [](auto& c) { c["points"][5]["objective_oracle"] = nullptr; },
        "points[5].feasible = true: a feasible point is settled with a finite objective_oracle");
    refused([](auto& c) { c["feasible_points"] = 29; },
            "feasible_points = 29: the points hold 30 feasible ones");
    refused([](auto& c) { c["interpolation"]["kvc"] = "cubic"; },
            "interpolation.kvc = \"cubic\": must be \"linear\" or \"log(kvc + 20000)\"");
    refused([](auto& c) { c["tuned_gains"] = {"ki"}; },
            "tuned_gains [\"ki\"]: each must be one of kp, kd, kvc, once");
    refused([](auto& c) { c["points"][0]["oracle_evaluations"] = -1; },
            "points[0].oracle_evaluations = -1: must be an integer >= 0");
    CHECK_THROWS_WITH(Schedule::from_json(nlohmann::json::array(), "s.json"),
                      "s.json: a schedule must be a JSON object");
  }

  // --- The CSV: one row per point, the requirement's margin in its own column.
  {
    const Schedule s = bilinear_schedule(tune::KvcInterpolation::linear);
    const std::string csv = s.csv();
    const std::string header =
        "theta_ref_deg,payload_kg,kp,kd,kvc,objective_oracle,objective_surrogate,feasible,"
        "stable,settled,overshoot_percent_margin,oracle_evaluations,surrogate_evaluations,"
        "wall_time_s,refined\n";
    CHECK(csv.rfind(header, 0) == 0);
    CHECK(std::count(csv.begin(), csv.end(), '\n') == 31);
    const tune::SchedulePoint& p = s.points[7];
    const std::string row = "10,0.3," + io::format_number(p.gains[0]) + "," +
                            io::format_number(p.gains[1]) + "," + io::format_number(p.gains[2]) +
                            "," + io::format_number(p.objective_oracle) +
                            ",nan,1,1,1,0.5,17,0,0,0\n";
    CHECK(csv.find("\n" + row) != std::string::npos);
  }
  return flextune_test::report();
}
